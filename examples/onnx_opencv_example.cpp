// Runs an xyolo model exported with `xyolo export MODEL --decode` in OpenCV DNN, with no xyolo
// code: one line per detection, "class confidence x1 y1 x2 y2" in the image's pixels.
// Usage: onnx_opencv_example MODEL.onnx IMAGE [WIDTH HEIGHT THRESHOLD]  (default 256 256 0.25)
#include <cstdio>
#include <cstdlib>
#include <opencv2/dnn.hpp>
#include <opencv2/imgcodecs.hpp>

int main(int argc, char** argv) {
  if (argc < 3)
    return std::fprintf(stderr, "usage: %s MODEL.onnx IMAGE [W H THRESH]\n", argv[0]), 2;
  const int width = argc > 4 ? std::atoi(argv[3]) : 256,
            height = argc > 4 ? std::atoi(argv[4]) : 256;
  const float threshold = argc > 5 ? float(std::atof(argv[5])) : .25f, nms = .45f;
  cv::dnn::Net net = cv::dnn::readNetFromONNX(argv[1]);
  const cv::Mat bgr = cv::imread(argv[2]);
  if (bgr.empty()) return std::fprintf(stderr, "%s: cannot read the image\n", argv[2]), 1;
  // RGB in [0, 1], stretched to the network's input, as the model was trained.
  net.setInput(cv::dnn::blobFromImage(bgr, 1 / 255.0, cv::Size(width, height), cv::Scalar(), true));
  const cv::Mat out = net.forward("detections");  // 1 x K x (4 + classes)
  const cv::Mat rows(out.size[1], out.size[2], CV_32F, const_cast<float*>(out.ptr<float>()));
  const double sx = double(bgr.cols) / width, sy = double(bgr.rows) / height;
  for (int cls = 0; cls < rows.cols - 4; ++cls) {  // per-class NMS, as Darknet's
    std::vector<cv::Rect2d> boxes;
    std::vector<float> scores;
    for (int r = 0; r < rows.rows; ++r) {
      const float* v = rows.ptr<float>(r);  // x1 y1 x2 y2 in input pixels, then confidences
      boxes.emplace_back(v[0] * sx, v[1] * sy, (v[2] - v[0]) * sx, (v[3] - v[1]) * sy);
      scores.push_back(v[4 + cls]);
    }
    std::vector<int> keep;
    cv::dnn::NMSBoxes(boxes, scores, threshold, nms, keep);
    for (int k : keep)
      std::printf("%d %.4f %.2f %.2f %.2f %.2f\n", cls, scores[k], boxes[k].x, boxes[k].y,
                  boxes[k].x + boxes[k].width, boxes[k].y + boxes[k].height);
  }
  return 0;
}
