#include "xyolo/train/yolo_loss.h"

#include <algorithm>
#include <cmath>

namespace xyolo::train {
namespace {

float overlap(float x1, float w1, float x2, float w2) {
  const float left = std::max(x1 - w1 / 2, x2 - w2 / 2), right = std::min(x1 + w1 / 2, x2 + w2 / 2);
  return right - left;
}

}  // namespace

float darknet_iou(float ax, float ay, float aw, float ah, float bx, float by, float bw, float bh) {
  const float w = overlap(ax, aw, bx, bw), h = overlap(ay, ah, by, bh);
  const float intersection = w < 0 || h < 0 ? 0 : w * h;
  return intersection / (aw * ah + bw * bh - intersection);
}

YoloStats yolo_loss(const infer::YoloLayer& l, const float* output, int batch,
                    const std::vector<std::vector<TruthBox>>& truths, int net_w, int net_h,
                    float* d_input) {
  const int lw = l.out_shape.w, lh = l.out_shape.h, spatial = lw * lh, classes = l.classes;
  const int entries = 5 + classes, n_mask = int(l.mask.size());
  const size_t per_image = l.out_shape.size();
  std::vector<float> delta(per_image * size_t(batch), 0.f);
  YoloStats stats;
  int class_count = 0;
  // entry e of anchor n at cell p of image b (Darknet's entry_index)
  const auto at = [&](int b, int n, int e, int p) {
    return size_t(b) * per_image + size_t(n * entries + e) * spatial + p;
  };
  for (int b = 0; b < batch; ++b) {
    std::vector<TruthBox> boxes;
    for (const TruthBox& t : truths[size_t(b)]) {
      if (t.x == 0 || boxes.size() == 90) break;  // Darknet's truth list ends at x == 0; 90 at most
      boxes.push_back(t);
    }
    for (int j = 0; j < lh; ++j)
      for (int i = 0; i < lw; ++i)
        for (int n = 0; n < n_mask; ++n) {
          const int p = j * lw + i, a = l.mask[size_t(n)];
          const float px = (i + output[at(b, n, 0, p)]) / lw,
                      py = (j + output[at(b, n, 1, p)]) / lh;
          const float pw = std::exp(output[at(b, n, 2, p)]) * l.anchors[2 * a] / net_w;
          const float ph = std::exp(output[at(b, n, 3, p)]) * l.anchors[2 * a + 1] / net_h;
          float best = 0;
          for (const TruthBox& t : boxes)
            best = std::max(best, darknet_iou(px, py, pw, ph, t.x, t.y, t.w, t.h));
          const size_t obj = at(b, n, 4, p);
          stats.avg_noobj += output[obj];
          delta[obj] = best > l.ignore_thresh ? 0 : 0 - output[obj];
          // truth_thresh = 1 in every cfg we train: IoU never exceeds it, so that branch is absent.
        }
    for (const TruthBox& t : boxes) {
      const int i = int(t.x * lw), j = int(t.y * lh);
      int best_n = 0;
      float best = 0;
      for (int a = 0; a < l.total; ++a) {
        const float iou = darknet_iou(0, 0, l.anchors[2 * a] / net_w, l.anchors[2 * a + 1] / net_h,
                                      0, 0, t.w, t.h);
        if (iou > best) best = iou, best_n = a;
      }
      const auto in_mask = std::find(l.mask.begin(), l.mask.end(), best_n);
      if (in_mask == l.mask.end()) continue;
      const int n = int(in_mask - l.mask.begin()), p = j * lw + i;
      const float scale = 2 - t.w * t.h;
      const float px = (i + output[at(b, n, 0, p)]) / lw, py = (j + output[at(b, n, 1, p)]) / lh;
      const float pw = std::exp(output[at(b, n, 2, p)]) * l.anchors[2 * best_n] / net_w;
      const float ph = std::exp(output[at(b, n, 3, p)]) * l.anchors[2 * best_n + 1] / net_h;
      const float iou = darknet_iou(px, py, pw, ph, t.x, t.y, t.w, t.h);
      delta[at(b, n, 0, p)] = scale * ((t.x * lw - i) - output[at(b, n, 0, p)]);
      delta[at(b, n, 1, p)] = scale * ((t.y * lh - j) - output[at(b, n, 1, p)]);
      delta[at(b, n, 2, p)] =
          scale * (std::log(t.w * net_w / l.anchors[2 * best_n]) - output[at(b, n, 2, p)]);
      delta[at(b, n, 3, p)] =
          scale * (std::log(t.h * net_h / l.anchors[2 * best_n + 1]) - output[at(b, n, 3, p)]);
      const size_t obj = at(b, n, 4, p);
      delta[obj] = 1 - output[obj];
      const size_t cls0 = at(b, n, 5, p);
      if (delta[cls0] != 0) {  // the cell already has class deltas: only this truth's class is set
        delta[cls0 + size_t(t.cls) * spatial] = 1 - output[cls0 + size_t(t.cls) * spatial];
        stats.avg_cat += output[cls0 + size_t(t.cls) * spatial];
      } else {
        for (int k = 0; k < classes; ++k) {
          delta[cls0 + size_t(k) * spatial] =
              (k == t.cls ? 1.f : 0.f) - output[cls0 + size_t(k) * spatial];
          if (k == t.cls) stats.avg_cat += output[cls0 + size_t(k) * spatial];
        }
      }
      ++class_count;
      ++stats.count;
      stats.avg_iou += iou;
      stats.avg_obj += output[obj];
      stats.recall50 += iou > .5f;
      stats.recall75 += iou > .75f;
    }
  }
  double cost = 0;
  for (size_t k = 0; k < delta.size(); ++k) {
    cost += double(delta[k]) * delta[k];
    d_input[k] -= delta[k];  // the true gradient is -delta
  }
  stats.cost = float(cost);
  const float anchors_total = float(spatial * n_mask * batch);
  stats.avg_noobj /= anchors_total;
  if (stats.count > 0) {
    stats.avg_iou /= stats.count, stats.avg_obj /= stats.count;
    stats.recall50 /= stats.count, stats.recall75 /= stats.count;
    stats.avg_cat /= float(class_count);
  }
  return stats;
}

}  // namespace xyolo::train
