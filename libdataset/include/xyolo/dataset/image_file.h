// Checks of image files on disk, before any of them is used.
#pragma once

#include <string>
#include <vector>

namespace xyolo::dataset {

enum class ImageKind { kUnknown, kJpeg, kPng };

// What the bytes of an image file say about it, without decoding the pixels.
struct ImageHeader {
  ImageKind kind = ImageKind::kUnknown;
  int width = 0;
  int height = 0;
  bool complete =
      false;  // the file ends as its format requires (JPEG EOI, PNG IEND): not truncated
};

// Reads the size and the end marker from a JPEG or PNG file's bytes. kind is kUnknown for anything
// else; width and height stay 0 where the header is cut short.
ImageHeader inspect_image_bytes(const std::vector<unsigned char>& bytes);

// Reads a whole file. Throws InputError (naming the file) when it cannot be read.
std::vector<unsigned char> read_file_bytes(const std::string& path);

// ".jpg" for JPEG, ".png" for PNG: the extension both Darknets map to ".txt" when they look for
// labels.
const char* canonical_extension(ImageKind kind);

}  // namespace xyolo::dataset
