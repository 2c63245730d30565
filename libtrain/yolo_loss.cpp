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
  // entry e of anchor n at cell p of image b (Darknet's entry_index)
  const auto at = [&](int b, int n, int e, int p) {
    return size_t(b) * per_image + size_t(n * entries + e) * spatial + p;
  };
  const auto shape_iou = [&](int a, const TruthBox& t) {
    return darknet_iou(0, 0, l.anchors[2 * a] / net_w, l.anchors[2 * a + 1] / net_h, 0, 0, t.w,
                       t.h);
  };
  // With iou_thresh < 1 a cell's deltas add up over the truths it learns and are then averaged,
  // as in AlexeyAB's darknet; without it a later truth overwrites, as in the original.
  const bool accumulate = l.iou_thresh < 1;
  // The deltas of truth t at anchor a (mask entry n) of its cell (i, j).
  const auto learn = [&](int b, const TruthBox& t, int a, int n, int i, int j) {
    const int p = j * lw + i;
    const float scale = (2 - t.w * t.h) * l.iou_normalizer;
    const float px = (i + output[at(b, n, 0, p)]) / lw, py = (j + output[at(b, n, 1, p)]) / lh;
    const float pw = std::exp(output[at(b, n, 2, p)]) * l.anchors[2 * a] / net_w;
    const float ph = std::exp(output[at(b, n, 3, p)]) * l.anchors[2 * a + 1] / net_h;
    const float iou = darknet_iou(px, py, pw, ph, t.x, t.y, t.w, t.h);
    const float targets[4] = {t.x * lw - i, t.y * lh - j, std::log(t.w * net_w / l.anchors[2 * a]),
                              std::log(t.h * net_h / l.anchors[2 * a + 1])};
    for (int e = 0; e < 4; ++e) {
      const float d = scale * (targets[e] - output[at(b, n, e, p)]);
      delta[at(b, n, e, p)] = accumulate ? delta[at(b, n, e, p)] + d : d;
    }
    const size_t obj = at(b, n, 4, p);
    delta[obj] = l.obj_normalizer * (1 - output[obj]);
    const size_t cls0 = at(b, n, 5, p);
    // A cell with class deltas already sets only this truth's class. The original Darknet tells
    // by class 0's delta, AlexeyAB's by this class's.
    if (delta[cls0 + (accumulate ? size_t(t.cls) * spatial : 0)] != 0) {
      delta[cls0 + size_t(t.cls) * spatial] = 1 - output[cls0 + size_t(t.cls) * spatial];
    } else {
      for (int k = 0; k < classes; ++k)
        delta[cls0 + size_t(k) * spatial] =
            (k == t.cls ? 1.f : 0.f) - output[cls0 + size_t(k) * spatial];
    }
    stats.avg_cat += output[cls0 + size_t(t.cls) * spatial];
    ++stats.count;
    stats.avg_iou += iou;
    stats.avg_obj += output[obj];
    stats.recall50 += iou > .5f;
    stats.recall75 += iou > .75f;
  };
  // AlexeyAB's averages_yolo_deltas: a learning cell's box deltas over its classes with a
  // positive delta.
  const auto average_box_deltas = [&](int b) {
    for (int n = 0; n < n_mask; ++n)
      for (int p = 0; p < spatial; ++p) {
        if (delta[at(b, n, 4, p)] == 0) continue;
        int classes_in_box = 0;
        for (int k = 0; k < classes; ++k) classes_in_box += delta[at(b, n, 5 + k, p)] > 0;
        if (classes_in_box > 0)
          for (int e = 0; e < 4; ++e) delta[at(b, n, e, p)] /= float(classes_in_box);
      }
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
          delta[obj] = best > l.ignore_thresh ? 0 : l.obj_normalizer * (0 - output[obj]);
          // truth_thresh = 1 in every cfg we train: IoU never exceeds it, so that branch is absent.
        }
    for (const TruthBox& t : boxes) {
      const int i = int(t.x * lw), j = int(t.y * lh);
      int best_n = 0;
      float best = 0;
      for (int a = 0; a < l.total; ++a) {
        const float iou = shape_iou(a, t);
        if (iou > best) best = iou, best_n = a;
      }
      for (size_t n = 0; n < l.mask.size(); ++n) {
        const int a = l.mask[n];
        // AlexeyAB's iou_thresh: the layer's other anchors whose shape fits the truth well enough
        if (a == best_n || (accumulate && shape_iou(a, t) > l.iou_thresh))
          learn(b, t, a, int(n), i, j);
      }
    }
    if (accumulate) average_box_deltas(b);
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
    stats.avg_cat /= float(stats.count);  // one class delta per truth learnt
  }
  return stats;
}

}  // namespace xyolo::train
