#include "xyolo/dataset/image_file.h"

#include <filesystem>
#include <fstream>

#include "xyolo/dataset/error.h"

namespace xyolo::dataset {
namespace {

int big_endian16(const unsigned char* p) {
  return (p[0] << 8) | p[1];
}
long big_endian32(const unsigned char* p) {
  return (long(p[0]) << 24) | (long(p[1]) << 16) | (long(p[2]) << 8) | long(p[3]);
}

// Walks the JPEG marker segments up to the first start-of-frame, which holds the size.
void inspect_jpeg(const std::vector<unsigned char>& b, ImageHeader& header) {
  size_t i = 2;
  while (i + 9 < b.size()) {
    if (b[i] != 0xFF) return;
    const unsigned char marker = b[i + 1];
    if (marker == 0xFF) {  // fill byte
      ++i;
      continue;
    }
    const bool start_of_frame =
        marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (start_of_frame) {
      header.height = big_endian16(&b[i + 5]);
      header.width = big_endian16(&b[i + 7]);
      return;
    }
    i += 2 + big_endian16(&b[i + 2]);
  }
}

// Cameras and editors may pad a JPEG after its end-of-image marker; a truncated one has none.
bool jpeg_has_end(const std::vector<unsigned char>& b) {
  const size_t window = std::min<size_t>(b.size(), 4096);
  for (size_t i = b.size() - window; i + 1 < b.size(); ++i)
    if (b[i] == 0xFF && b[i + 1] == 0xD9) return true;
  return false;
}

}  // namespace

ImageHeader inspect_image_bytes(const std::vector<unsigned char>& b) {
  ImageHeader header;
  static const unsigned char kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) {
    header.kind = ImageKind::kJpeg;
    inspect_jpeg(b, header);
    header.complete = jpeg_has_end(b);
  } else if (b.size() >= 8 && std::equal(kPngSignature, kPngSignature + 8, b.begin())) {
    header.kind = ImageKind::kPng;
    if (b.size() >= 24) {
      header.width = int(big_endian32(&b[16]));
      header.height = int(big_endian32(&b[20]));
    }
    static const unsigned char kIend[4] = {'I', 'E', 'N', 'D'};
    header.complete = b.size() >= 20 && std::equal(kIend, kIend + 4, b.end() - 8);
  }
  return header;
}

std::vector<unsigned char> read_file_bytes(const std::string& path) {
  // A folder opens as a stream too, and tells a size of 2^63 - 1 (found by fuzz_darknet_dataset).
  std::error_code ignored;
  if (!std::filesystem::is_regular_file(path, ignored))
    throw InputError(
        {path, 0}, std::filesystem::exists(path, ignored) ? "not a regular file" : "no such file");
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw InputError({path, 0}, "cannot open file");
  const std::streamsize size = in.tellg();
  std::vector<unsigned char> bytes(size > 0 ? size_t(size) : 0);
  in.seekg(0);
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), size))
    throw InputError({path, 0}, "cannot read file");
  return bytes;
}

const char* canonical_extension(ImageKind kind) {
  switch (kind) {
    case ImageKind::kJpeg:
      return ".jpg";
    case ImageKind::kPng:
      return ".png";
    default:
      return "";
  }
}

}  // namespace xyolo::dataset
