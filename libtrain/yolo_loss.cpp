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

namespace {

// Darknet's box_giou: the IoU less the share of the enclosing box that neither box covers.
float darknet_giou(float ax, float ay, float aw, float ah, float bx, float by, float bw, float bh) {
  const float w = overlap(ax, aw, bx, bw), h = overlap(ay, ah, by, bh);
  const float intersection = w < 0 || h < 0 ? 0 : w * h;
  const float uni = aw * ah + bw * bh - intersection, iou = intersection / uni;
  const float enclose = (std::max(ax + aw / 2, bx + bw / 2) - std::min(ax - aw / 2, bx - bw / 2)) *
                        (std::max(ay + ah / 2, by + bh / 2) - std::min(ay - ah / 2, by - bh / 2));
  return enclose > 0 ? iou - (enclose - uni) / enclose : iou;
}

}  // namespace

Box iou_loss_direction(const Box& p, const Box& t, infer::IouLoss loss) {
  using infer::IouLoss;
  // Edges: top, bottom, left, right of the prediction and of the truth.
  const float p_top = p.y - p.h / 2, p_bot = p.y + p.h / 2, p_left = p.x - p.w / 2,
              p_right = p.x + p.w / 2;
  const float t_top = t.y - t.h / 2, t_bot = t.y + t.h / 2, t_left = t.x - t.w / 2,
              t_right = t.x + t.w / 2;
  const float inter_h = std::min(p_bot, t_bot) - std::max(p_top, t_top);
  const float inter_w = std::min(p_right, t_right) - std::max(p_left, t_left);
  const float inter = inter_w * inter_h;
  const float uni =
      (p_bot - p_top) * (p_right - p_left) + (t_bot - t_top) * (t_right - t_left) - inter;
  const bool apart = inter_w <= 0 || inter_h <= 0;
  // Derivatives by the prediction's edges, in the order top, bottom, left, right.
  const float d_inter[4] = {p_top > t_top ? -inter_w : 0, p_bot < t_bot ? inter_w : 0,
                            p_left > t_left ? -inter_h : 0, p_right < t_right ? inter_h : 0};
  const float d_area[4] = {-p.w, p.w, -p.h, p.h};
  float d_union[4], d_iou[4];
  for (int e = 0; e < 4; ++e) {
    d_union[e] = d_area[e] - d_inter[e];
    d_iou[e] = uni > 0 ? (uni * d_inter[e] - inter * d_union[e]) / (uni * uni) : 0;
  }
  const float enclose_w = std::max(p_right, t_right) - std::min(p_left, t_left);
  const float enclose_h = std::max(p_bot, t_bot) - std::min(p_top, t_top);
  if (loss == IouLoss::giou) {
    const float area = enclose_w * enclose_h;
    const float d_enclose[4] = {p_top < t_top ? -enclose_w : 0, p_bot > t_bot ? enclose_w : 0,
                                p_left < t_left ? -enclose_h : 0,
                                p_right > t_right ? enclose_h : 0};
    for (int e = 0; e < 4; ++e) {
      // Division by a zero area gives NaN, which the caller zeroes, as AlexeyAB's fix_nan_inf.
      const float term = (area * d_union[e] - uni * d_enclose[e]) / (area * area);
      d_iou[e] = apart ? term : area > 0 ? d_iou[e] + term : d_iou[e];
    }
  }
  Box d{d_iou[2] + d_iou[3], d_iou[0] + d_iou[1], d_iou[3] - d_iou[2], d_iou[1] - d_iou[0]};
  if (loss != IouLoss::diou && loss != IouLoss::ciou) return d;
  // The centre distance squared over the enclosing box's diagonal squared, and its derivatives:
  // an enclosing edge moves with the prediction only where the prediction's edge is outside.
  const float dist = (p.x - t.x) * (p.x - t.x) + (p.y - t.y) * (p.y - t.y);
  const float diag = enclose_w * enclose_w + enclose_h * enclose_h;
  const float grow_x = float(p_right > t_right) - float(p_left < t_left);
  const float grow_y = float(p_bot > t_bot) - float(p_top < t_top);
  const float grow_w = .5f * (float(p_right > t_right) + float(p_left < t_left));
  const float grow_h = .5f * (float(p_bot > t_bot) + float(p_top < t_top));
  Box dd{(2 * (t.x - p.x) * diag - 2 * enclose_w * grow_x * dist) / (diag * diag),
         (2 * (t.y - p.y) * diag - 2 * enclose_h * grow_y * dist) / (diag * diag),
         2 * enclose_w * grow_w * dist / (diag * diag),
         2 * enclose_h * grow_h * dist / (diag * diag)};
  if (loss == IouLoss::ciou) {
    const double pi2 = M_PI * M_PI;
    const float angle = float(std::atan(t.w / t.h) - std::atan(p.w / p.h));
    const float aspect = float(4 / pi2) * angle * angle;
    const float alpha = aspect / (1 - inter / uni + aspect + 1e-6f);
    dd.w += alpha * float(8 / pi2) * angle * p.h;
    dd.h += alpha * float(-8 / pi2) * angle * p.w;
  }
  if (apart) return dd;
  if (diag > 0) d = {d.x + dd.x, d.y + dd.y, d.w + dd.w, d.h + dd.h};
  return d;
}

YoloStats yolo_loss(const infer::YoloLayer& l, const float* output, int batch,
                    const std::vector<std::vector<TruthBox>>& truths, int net_w, int net_h,
                    float* d_input) {
  const int lw = l.out_shape.w, lh = l.out_shape.h, spatial = lw * lh, classes = l.classes;
  const int entries = 5 + classes, n_mask = int(l.mask.size());
  const size_t per_image = l.out_shape.size();
  std::vector<float> delta(per_image * size_t(batch), 0.f);
  YoloStats stats;
  double box_loss = 0;  // with an IoU loss: the sum over learned truths of 1 - IoU (or 1 - GIoU)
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
    if (l.iou_loss == infer::IouLoss::mse) {
      const float targets[4] = {t.x * lw - i, t.y * lh - j,
                                std::log(t.w * net_w / l.anchors[2 * a]),
                                std::log(t.h * net_h / l.anchors[2 * a + 1])};
      for (int e = 0; e < 4; ++e) {
        const float d = scale * (targets[e] - output[at(b, n, e, p)]);
        delta[at(b, n, e, p)] = accumulate ? delta[at(b, n, e, p)] + d : d;
      }
    } else {
      box_loss +=
          1 - (l.iou_loss == infer::IouLoss::giou ? darknet_giou(px, py, pw, ph, t.x, t.y, t.w, t.h)
                                                  : iou);
      // AlexeyAB's IoU losses: no 2 - w * h scale, w and h through exp, NaN and infinity zeroed,
      // bounded by max_delta, and always added to what the cell has.
      const Box d = iou_loss_direction({px, py, pw > 0 ? pw : 1, ph > 0 ? ph : 1},
                                       {t.x, t.y, t.w, t.h}, l.iou_loss);
      const float raw[4] = {d.x, d.y, d.w * std::exp(output[at(b, n, 2, p)]),
                            d.h * std::exp(output[at(b, n, 3, p)])};
      for (int e = 0; e < 4; ++e) {
        const float v = raw[e] * l.iou_normalizer;
        delta[at(b, n, e, p)] += std::isfinite(v) ? std::clamp(v, -l.max_delta, l.max_delta) : 0;
      }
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
  if (l.iou_loss != infer::IouLoss::mse) {
    // With an IoU loss the box deltas are a direction, not an error: AlexeyAB's layer reports the
    // mean IoU loss over the truths it learned, times iou_normalizer, and the squared deltas of
    // objectness and classes, times obj_normalizer (as his yolo_layer.c does, show_details=1).
    double box_cost = 0;
    for (int b = 0; b < batch; ++b)
      for (int n = 0; n < n_mask; ++n)
        for (int e = 0; e < 4; ++e)
          for (int p = 0; p < spatial; ++p)
            box_cost += double(delta[at(b, n, e, p)]) * delta[at(b, n, e, p)];
    stats.cost = float(l.iou_normalizer * box_loss / std::max(stats.count, 1) +
                       l.obj_normalizer * (cost - box_cost));
  }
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
