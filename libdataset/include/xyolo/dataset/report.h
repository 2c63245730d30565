// What validation and conversion found: problems with their places, and counts.
#pragma once

#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "xyolo/dataset/error.h"

namespace xyolo::dataset {

enum class Severity { kError, kWarning };

struct Problem {
  Severity severity = Severity::kError;
  SourceLocation where;
  std::string image;    // the image concerned, if any
  int annotation = -1;  // 0-based index of the annotation in its image, -1 for the image itself
  std::string message;
  // "FILE:LINE: error: MESSAGE (image NAME, annotation K)".
  std::string str() const;
};

struct Counts {
  int images = 0;
  int negatives = 0;                 // images kept with no box
  std::map<std::string, int> boxes;  // class name -> boxes written
  int annotations = 0;               // annotations read
  int not_in_image = 0;
  int blurred_kept = 0;
  int concealed_kept = 0;
  std::map<std::string, int>
      dropped_by_type;  // known types not converted (robot, L-Intersection, ...)
  int dropped_blurred = 0;
  int dropped_concealed = 0;
  int goalpost_foot_not_visible = 0;  // lowest point on the image's bottom edge
  std::map<std::string, int> unknown_types;
  int duplicates = 0;
  int clipped = 0;  // annotations with points up to 1 px outside, clipped
  void add(const Counts& other);
};

// Collects problems from several threads. Errors stop a conversion; warnings stop it in strict
// mode.
class Report {
 public:
  void add(Problem problem);
  void error(SourceLocation where, std::string image, int annotation, std::string message);
  void warning(SourceLocation where, std::string image, int annotation, std::string message);
  int errors() const;
  int warnings() const;
  bool ok(bool strict) const { return errors() == 0 && (!strict || warnings() == 0); }
  // Problems sorted by file and line, so reports are stable whatever the thread order.
  std::vector<Problem> problems() const;
  void add_counts(const Counts& counts);
  const Counts& counts() const { return counts_; }  // read once the work is done

  // The JSON report of schemas/validation-report.schema.json (without "exports", added by the
  // caller).
  nlohmann::json to_json(bool strict) const;
  // The terminal summary: the first `max_problems` problems, then the counts.
  std::string summary(bool strict, size_t max_problems = 20) const;

 private:
  mutable std::mutex mutex_;
  std::vector<Problem> problems_;
  Counts counts_;
};

}  // namespace xyolo::dataset
