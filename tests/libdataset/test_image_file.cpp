#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "xyolo/dataset/image_file.h"

using namespace xyolo::dataset;

namespace {
std::vector<unsigned char> encode(const char* ext, int width, int height) {
  std::vector<unsigned char> bytes;
  cv::imencode(ext, cv::Mat(height, width, CV_8UC3, cv::Scalar(10, 200, 30)), bytes);
  return bytes;
}
}  // namespace

TEST(ImageFile, ReadsSizesAndEndMarkers) {
  for (const char* ext : {".jpg", ".png"}) {
    std::vector<unsigned char> bytes = encode(ext, 608, 800);
    ImageHeader header = inspect_image_bytes(bytes);
    EXPECT_EQ(header.kind, std::string(ext) == ".jpg" ? ImageKind::kJpeg : ImageKind::kPng) << ext;
    EXPECT_EQ(header.width, 608) << ext;
    EXPECT_EQ(header.height, 800) << ext;
    EXPECT_TRUE(header.complete) << ext;
    bytes.resize(bytes.size() - 20);
    EXPECT_FALSE(inspect_image_bytes(bytes).complete) << ext << " cut short";
  }
  EXPECT_EQ(inspect_image_bytes({'G', 'I', 'F', '8', '9', 'a'}).kind, ImageKind::kUnknown);
  EXPECT_EQ(inspect_image_bytes({}).kind, ImageKind::kUnknown);
  const std::vector<unsigned char> stub = {0xFF, 0xD8, 0xFF};
  EXPECT_EQ(inspect_image_bytes(stub).width, 0) << "a header cut before the frame has no size";
}
