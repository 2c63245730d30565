#include "xyolo/infer/evaluate.h"

#include <algorithm>

namespace xyolo::infer {
namespace {

struct Ranked {
  float confidence;
  int cls;
  int truth;  // global truth index, -1 when unmatched
};

double average_precision(const std::vector<double>& precision, const std::vector<double>& recall,
                         int points) {
  if (precision.empty()) return 0;
  double ap = 0;
  if (points == 0) {
    double last_recall = recall.back(), last_precision = precision.back();
    for (int rank = int(precision.size()) - 2; rank >= 0; --rank) {
      ap += (last_recall - recall[rank]) * last_precision;
      last_recall = recall[rank];
      last_precision = std::max(last_precision, precision[rank]);
    }
    return ap + last_recall * last_precision;  // the area down to recall 0
  }
  for (int point = 0; point < points; ++point) {
    const double r = points > 1 ? double(point) / (points - 1) : 0;
    double best = 0;
    for (size_t rank = 0; rank < precision.size(); ++rank)
      if (recall[rank] >= r) best = std::max(best, precision[rank]);
    ap += best;
  }
  return ap / points;
}

}  // namespace

Evaluation evaluate(const std::vector<ImageEvaluation>& images,
                    const std::vector<std::string>& names, const EvaluationOptions& options) {
  const int classes = int(names.size());
  Evaluation result;
  result.per_class.resize(classes);
  for (int k = 0; k < classes; ++k) result.per_class[k].name = names[k];
  std::vector<Ranked> ranked;
  int truth_base = 0, total_truths = 0;
  double iou_sum = 0;
  for (const ImageEvaluation& image : images) {
    for (const Truth& t : image.truths)
      if (t.cls >= 0 && t.cls < classes) ++result.per_class[t.cls].truths, ++total_truths;
    std::vector<int> image_matches;  // truth index of every earlier detection of this image
    for (const Detection& d : image.detections) {
      if (d.cls < 0 || d.cls >= classes) continue;
      int truth = -1;
      float best = 0;
      for (size_t j = 0; j < image.truths.size(); ++j) {
        const float overlap = iou(d.box, image.truths[j].box);
        if (overlap > options.iou_threshold && image.truths[j].cls == d.cls && overlap > best)
          best = overlap, truth = truth_base + int(j);
      }
      ranked.push_back({d.confidence, d.cls, truth});
      if (d.confidence > options.thresh) {
        const bool taken =
            std::find(image_matches.begin(), image_matches.end(), truth) != image_matches.end();
        if (truth >= 0 && !taken) {
          ++result.tp, ++result.per_class[d.cls].tp;
          iou_sum += best;
        } else {
          ++result.fp, ++result.per_class[d.cls].fp;
        }
      }
      image_matches.push_back(truth);
    }
    truth_base += int(image.truths.size());
  }
  std::stable_sort(ranked.begin(), ranked.end(),
                   [](const Ranked& a, const Ranked& b) { return a.confidence > b.confidence; });
  std::vector<bool> taken(size_t(truth_base), false);
  for (int k = 0; k < classes; ++k) {
    std::vector<double> precision, recall;
    int tp = 0, fp = 0;
    for (const Ranked& r : ranked) {  // every rank, as AlexeyAB carries each class's counts forward
      if (r.cls == k) {
        if (r.truth >= 0 && !taken[r.truth])
          taken[r.truth] = true, ++tp;
        else
          ++fp;
      }
      precision.push_back(tp + fp > 0 ? double(tp) / (tp + fp) : 0);
      recall.push_back(result.per_class[k].truths > 0 ? double(tp) / result.per_class[k].truths
                                                      : 0);
      if (r.cls == k)
        result.per_class[k].curve.push_back({r.confidence, precision.back(), recall.back()});
    }
    result.per_class[k].ap = average_precision(precision, recall, options.points);
    result.map += result.per_class[k].ap / std::max(classes, 1);
  }
  result.fn = total_truths - result.tp;
  result.precision = result.tp + result.fp > 0 ? double(result.tp) / (result.tp + result.fp) : 0;
  result.recall = total_truths > 0 ? double(result.tp) / total_truths : 0;
  result.f1 = f1_score(result.precision, result.recall);
  result.average_iou = result.tp + result.fp > 0 ? iou_sum / (result.tp + result.fp) : 0;
  return result;
}

double f1_score(double precision, double recall) {
  return precision + recall > 0 ? 2 * precision * recall / (precision + recall) : 0;
}

PrPoint best_f1_point(const std::vector<PrPoint>& curve) {
  PrPoint best;
  double best_f1 = -1;
  for (const PrPoint& p : curve) {
    const double f1 = f1_score(p.precision, p.recall);
    if (f1 > best_f1) best_f1 = f1, best = p;
  }
  return best;
}

}  // namespace xyolo::infer
