#include "xyolo/dataset/report.h"

#include <algorithm>
#include <sstream>

#include <nlohmann/json.hpp>

namespace xyolo::dataset {

std::string Problem::str() const {
  std::string text =
      where.str() + ": " + (severity == Severity::kError ? "error" : "warning") + ": " + message;
  if (!image.empty()) {
    text += " (image " + image;
    if (annotation >= 0) text += ", annotation " + std::to_string(annotation);
    text += ")";
  }
  return text;
}

void Counts::add(const Counts& o) {
  images += o.images;
  negatives += o.negatives;
  for (const auto& [k, v] : o.boxes) boxes[k] += v;
  annotations += o.annotations;
  not_in_image += o.not_in_image;
  blurred_kept += o.blurred_kept;
  concealed_kept += o.concealed_kept;
  for (const auto& [k, v] : o.dropped_by_type) dropped_by_type[k] += v;
  dropped_blurred += o.dropped_blurred;
  dropped_concealed += o.dropped_concealed;
  goalpost_foot_not_visible += o.goalpost_foot_not_visible;
  for (const auto& [k, v] : o.unknown_types) unknown_types[k] += v;
  duplicates += o.duplicates;
  clipped += o.clipped;
}

void Report::add(Problem problem) {
  std::lock_guard<std::mutex> lock(mutex_);
  problems_.push_back(std::move(problem));
}

void Report::error(SourceLocation where, std::string image, int annotation, std::string message) {
  add({Severity::kError, std::move(where), std::move(image), annotation, std::move(message)});
}

void Report::warning(SourceLocation where, std::string image, int annotation, std::string message) {
  add({Severity::kWarning, std::move(where), std::move(image), annotation, std::move(message)});
}

void Report::add_counts(const Counts& counts) {
  std::lock_guard<std::mutex> lock(mutex_);
  counts_.add(counts);
}

int Report::errors() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return int(std::count_if(problems_.begin(), problems_.end(),
                           [](const Problem& p) { return p.severity == Severity::kError; }));
}

int Report::warnings() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return int(problems_.size()) -
         int(std::count_if(problems_.begin(), problems_.end(),
                           [](const Problem& p) { return p.severity == Severity::kError; }));
}

std::vector<Problem> Report::problems() const {
  std::vector<Problem> sorted;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    sorted = problems_;
  }
  std::stable_sort(sorted.begin(), sorted.end(), [](const Problem& a, const Problem& b) {
    if (a.where.file != b.where.file) return a.where.file < b.where.file;
    if (a.where.line != b.where.line) return a.where.line < b.where.line;
    return a.annotation < b.annotation;
  });
  return sorted;
}

nlohmann::json Report::to_json(bool strict) const {
  nlohmann::json problems = nlohmann::json::array();
  for (const Problem& p : this->problems()) {
    nlohmann::json item = {{"severity", p.severity == Severity::kError ? "error" : "warning"},
                           {"file", p.where.file},
                           {"line", p.where.line},
                           {"message", p.message}};
    if (!p.image.empty()) item["image"] = p.image;
    item["annotation"] = p.annotation;
    problems.push_back(item);
  }
  const Counts& c = counts_;
  nlohmann::json counts_json = {{"images", c.images},
                                {"negatives", c.negatives},
                                {"boxes", c.boxes},
                                {"annotations", c.annotations},
                                {"not_in_image", c.not_in_image},
                                {"blurred_kept", c.blurred_kept},
                                {"concealed_kept", c.concealed_kept},
                                {"dropped_by_type", c.dropped_by_type},
                                {"dropped_blurred", c.dropped_blurred},
                                {"dropped_concealed", c.dropped_concealed},
                                {"goalpost_foot_not_visible", c.goalpost_foot_not_visible},
                                {"unknown_types", c.unknown_types},
                                {"duplicates", c.duplicates},
                                {"clipped", c.clipped}};
  return {{"version", 1},           {"ok", ok(strict)},
          {"strict", strict},       {"errors", errors()},
          {"warnings", warnings()}, {"problems", problems},
          {"counts", counts_json},  {"exports", nlohmann::json::array()}};
}

std::string Report::summary(bool strict, size_t max_problems) const {
  std::ostringstream out;
  const std::vector<Problem> all = problems();
  for (size_t i = 0; i < all.size() && i < max_problems; ++i) out << all[i].str() << "\n";
  if (all.size() > max_problems)
    out << "... and " << all.size() - max_problems << " more problem(s) in the JSON report\n";
  const Counts& c = counts_;
  out << c.images << " images, " << c.annotations << " annotations -> ";
  bool first = true;
  for (const auto& [name, n] : c.boxes)
    out << (first ? "" : ", ") << n << " " << name, first = false;
  if (first) out << "no boxes";
  out << "\n";
  if (c.images > 0)
    out << "negatives (no box): " << c.negatives << " (" << (100 * c.negatives / c.images)
        << "%)\n";
  out << "not in image: " << c.not_in_image << ", blurred kept: " << c.blurred_kept
      << ", concealed kept: " << c.concealed_kept << ", dropped blurred: " << c.dropped_blurred
      << ", dropped concealed: " << c.dropped_concealed << "\n";
  out << "goal posts with the foot out of view (dropped): " << c.goalpost_foot_not_visible
      << ", duplicates dropped: " << c.duplicates << ", clipped: " << c.clipped << "\n";
  if (!c.dropped_by_type.empty()) {
    out << "dropped by type:";
    for (const auto& [t, n] : c.dropped_by_type) out << " " << t << " " << n << ";";
    out << "\n";
  }
  if (!c.unknown_types.empty()) {
    out << "unknown types (dropped):";
    for (const auto& [t, n] : c.unknown_types) out << " " << t << " " << n << ";";
    out << "\n";
  }
  out << errors() << " error(s), " << warnings() << " warning(s)"
      << (strict && warnings() > 0 ? " (strict: warnings fail)" : "") << "\n";
  return out.str();
}

}  // namespace xyolo::dataset
