#include "xyolo/train/loss_curve.h"

#include <algorithm>
#include <cctype>
#include <climits>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <ceres/ceres.h>

namespace xyolo::train {
namespace {

// The families, f(t; p): pow3 c + a t^-alpha and exp3 c + a exp(-b t) with p = {c, a, rate};
// log-power a / (1 + (t / e^b)^alpha) (Domhan et al. 2015) with p = {a, b, alpha}.
enum class Family { kPow3, kExp3, kLogPower };
constexpr Family kFamilies[] = {Family::kPow3, Family::kExp3, Family::kLogPower};
const char* family_name(Family f) {
  return f == Family::kPow3 ? "pow3" : f == Family::kExp3 ? "exp3" : "log-power";
}

template <typename T>
T family_value(Family f, const T* p, double t) {
  switch (f) {
    case Family::kPow3:
      return p[0] + p[1] * ceres::pow(T(t), -p[2]);
    case Family::kExp3:
      return p[0] + p[1] * ceres::exp(-p[2] * T(t));
    default:
      return p[0] / (T(1) + ceres::exp(p[2] * (T(std::log(t)) - p[1])));
  }
}

struct Residual {
  Family family;
  double t, y;
  template <typename T>
  bool operator()(const T* p, T* r) const {
    r[0] = family_value(family, p, t) - T(y);
    return true;
  }
};

struct Fit {
  double p[3];
  double residual_sigma = 0;
  double prediction_variance(Family f, double t) const;  // set by fit()
  double covariance[9] = {};
  bool ok = false;
};

double Fit::prediction_variance(Family f, double t) const {
  // Delta method: g^T C g with g = df/dp at t (forward-mode autodiff).
  using Jet = ceres::Jet<double, 3>;
  const Jet q[3] = {Jet(p[0], 0), Jet(p[1], 1), Jet(p[2], 2)};
  const Jet value = family_value(f, q, t);
  double v = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) v += value.v[i] * covariance[i * 3 + j] * value.v[j];
  return std::max(0.0, v);
}

// Starting values and bounds: decaying curves only.
void start_and_bound(Family family, const std::vector<double>& t, const std::vector<double>& y,
                     double* p, ceres::Problem& problem) {
  const double last = y.back(), first = y.front();
  if (family == Family::kLogPower) {  // a / 2 at t = e^b: start at the first point
    p[0] = 2 * first, p[1] = std::log(t.front()), p[2] = 0.5;
    problem.SetParameterLowerBound(p, 0, 0);
    // alpha <= 1 keeps it convex, a decay that slows as a learning curve's does at a constant
    // rate; above 1 it is a plateau then a cliff (a held-out run's flat stretch after burn-in
    // was extrapolated to a cliff: 0.79 predicted, 1.60 final; docs/benchmarks.md, session 5).
    problem.SetParameterLowerBound(p, 2, 1e-3);
    problem.SetParameterUpperBound(p, 2, 1);
    return;
  }
  p[0] = std::max(0.0, last * 0.8);
  p[1] = std::max(1e-3, first - p[0]);
  p[2] = family == Family::kPow3 ? 0.5 : 1.0 / std::max(1.0, t.back() - t.front());
  problem.SetParameterLowerBound(p, 1, 0);
  problem.SetParameterLowerBound(p, 2, 1e-9);
  problem.SetParameterUpperBound(p, 2, family == Family::kPow3 ? 5 : 1);
}

// A lower limit on one parameter where the best fit often sits on it. pow3's and exp3's floor c
// >= 0 (a loss has none below 0; free, c ran off to -34 on curves still falling at a constant
// rate). Log-power's midpoint e^b at most 20x before the first point (free, the fit walks off to
// the pure power law, b -> -inf). As bounds, the solver crept along them for 100-200 iterations.
struct Limit {
  int index;
  double value;
};

Limit limit_of(Family family, const std::vector<double>& t) {
  return family == Family::kLogPower ? Limit{1, std::log(t.front()) - 3} : Limit{0, 0};
}

// d cost / d p[index] of the robust fit (Cauchy, scale s; cost 1/2 sum rho(r^2)) at p: the sum of
// r / (1 + r^2 / s^2) x df/dp[index].
double cost_gradient(Family family, const std::vector<double>& t, const std::vector<double>& y,
                     const double* p, double s, int index) {
  using Jet = ceres::Jet<double, 1>;
  Jet q[3] = {Jet(p[0]), Jet(p[1]), Jet(p[2])};
  q[index].v[0] = 1;
  double gradient = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    const Jet f = family_value(family, q, t[i]);
    const double r = f.a - y[i];
    gradient += r / (1 + r * r / (s * s)) * f.v[0];
  }
  return gradient;
}

// Solves with the limited parameter held at its limit (a SubsetManifold) where the optimum sits
// there, that is where the cost rises as it moves off; free otherwise, held after all if the free
// fit crosses the limit.
void solve_within_limit(Family family, const std::vector<double>& t, const std::vector<double>& y,
                        double robust_scale, double* p, ceres::Problem& problem,
                        ceres::Solver::Summary& summary) {
  ceres::Solver::Options options;
  options.max_num_iterations = 200;
  options.logging_type = ceres::SILENT;
  const Limit limit = limit_of(family, t);
  const auto hold = [&] {
    p[limit.index] = limit.value;
    problem.SetManifold(p, new ceres::SubsetManifold(3, {limit.index}));
    ceres::Solve(options, &problem, &summary);
  };
  if (p[limit.index] <= limit.value) {
    hold();
    if (cost_gradient(family, t, y, p, robust_scale, limit.index) >= 0) return;
    problem.SetManifold(p, nullptr);
  }
  ceres::Solve(options, &problem, &summary);
  if (p[limit.index] < limit.value) hold();
}

// start: parameters to begin from (the fit on the cross-validation split), else the family's own.
Fit fit(Family family, const std::vector<double>& t, const std::vector<double>& y,
        const double* start = nullptr) {
  Fit result;
  const double last = y.back(), first = y.front();
  ceres::Problem problem;
  const double robust_scale = 0.1 * std::max(1e-6, std::fabs(first - last)) + 1e-3;
  for (size_t i = 0; i < t.size(); ++i)
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<Residual, 1, 3>(new Residual{family, t[i], y[i]}),
        new ceres::CauchyLoss(robust_scale), result.p);
  start_and_bound(family, t, y, result.p, problem);
  if (start) std::copy(start, start + 3, result.p);
  ceres::Solver::Summary summary;
  solve_within_limit(family, t, y, robust_scale, result.p, problem, summary);
  result.ok = summary.IsSolutionUsable();
  // Robust spread (1.4826 x median |residual|): spikes must not widen every prediction.
  std::vector<double> absolute;
  for (size_t i = 0; i < t.size(); ++i)
    absolute.push_back(std::fabs(family_value(family, result.p, t[i]) - y[i]));
  std::nth_element(absolute.begin(), absolute.begin() + absolute.size() / 2, absolute.end());
  result.residual_sigma = 1.4826 * absolute[absolute.size() / 2];
  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::DENSE_SVD;
  covariance_options.null_space_rank = -1;  // pseudo-inverse where the fit is degenerate
  // The covariance with every parameter free: a parameter held at its limit is still uncertain
  // (held, exp3's floor on a flat stretch gave a confident linear decline, 1.27 for a final 1.60).
  problem.SetManifold(result.p, nullptr);
  ceres::Covariance covariance(covariance_options);
  const std::vector<std::pair<const double*, const double*>> blocks = {{result.p, result.p}};
  if (covariance.Compute(blocks, &problem)) {
    covariance.GetCovarianceBlock(result.p, result.p, result.covariance);
    const double scale =
        result.residual_sigma * result.residual_sigma;  // residuals were not whitened
    for (double& c : result.covariance) c *= scale;
  }
  return result;
}

// A hand-written reader of Darknet's iteration lines, in place of the std::regex this file had
// (which ran on the whole file read into memory): on a 1 GB AlexeyAB log (1.5 M iterations, 9 M
// lines), `xyolo loss-check` took 58.8 s and 3.26 GB before, 3.1 s and 87 MB with this reader
// and the stream (docs/reliability.md). It accepts what the regex did:
//   ^\s*(\d+):\s*([-+0-9.eEnaif]+),\s*([-+0-9.eEnaif]+) avg( loss)?,\s*([-+0-9.eE]+) rate
class LineCursor {
 public:
  explicit LineCursor(const std::string& line) : p_(line.data()), end_(p_ + line.size()) {}
  void skip_spaces() {
    while (p_ < end_ && std::isspace(static_cast<unsigned char>(*p_))) ++p_;
  }
  bool literal(const char* text) {
    const size_t n = std::strlen(text);
    if (size_t(end_ - p_) < n || std::memcmp(p_, text, n) != 0) return false;
    p_ += n;
    return true;
  }
  // Digits as an iteration (clamped at INT_MAX, and `fits` false past it); false when none.
  bool iteration(int& value, bool& fits) {
    const char* start = p_;
    long long v = 0;
    while (p_ < end_ && std::isdigit(static_cast<unsigned char>(*p_))) {
      if (v <= INT_MAX) v = v * 10 + (*p_ - '0');
      ++p_;
    }
    fits = v <= INT_MAX;
    value = int(std::min<long long>(v, INT_MAX));
    return p_ > start;
  }
  // The longest run of the characters in `allowed`, read as a number by strtod (its prefix, as
  // the regex's match was); false when the run is empty.
  bool number(const char* allowed, double& value) {
    const char* start = p_;
    while (p_ < end_ && *p_ && std::strchr(allowed, *p_)) ++p_;
    if (p_ == start) return false;
    value = std::strtod(std::string(start, p_).c_str(), nullptr);
    return true;
  }

 private:
  const char* p_;
  const char* end_;
};

enum class DarknetLine { kNone, kIterationLike, kDarknet, kAlexeyAB };

DarknetLine read_darknet_line(const std::string& line, int& iteration, double& loss, double& avg) {
  static const char* kLossChars = "-+0123456789.eEnaif";
  LineCursor c(line);
  c.skip_spaces();
  bool fits = true;
  if (!c.iteration(iteration, fits) || !c.literal(":")) return DarknetLine::kNone;
  c.skip_spaces();
  if (!c.number(kLossChars, loss) || !c.literal(",")) return DarknetLine::kNone;
  c.skip_spaces();
  double rate = 0;
  if (!c.number(kLossChars, avg) || !c.literal(" avg")) return DarknetLine::kIterationLike;
  const bool alexeyab = c.literal(" loss");
  if (!c.literal(",")) return DarknetLine::kIterationLike;
  c.skip_spaces();
  if (!c.number("-+0123456789.eE", rate) || !c.literal(" rate") || !fits)
    return DarknetLine::kIterationLike;
  return alexeyab ? DarknetLine::kAlexeyAB : DarknetLine::kDarknet;
}

void read_csv_row(const std::string& line, int number, LossCurve& curve) {
  std::vector<std::string> fields;
  std::stringstream row(line);
  for (std::string f; std::getline(row, f, ',');) fields.push_back(f);
  try {
    if (fields.size() < 4) throw std::invalid_argument("short");
    const int iteration = std::stoi(fields[0]);
    const double loss = std::stod(fields[2]), avg = std::stod(fields[3]);
    const bool has_map = fields.size() >= 8 && !fields[7].empty();
    const double map = has_map ? std::stod(fields[7]) : 0;
    curve.iteration.push_back(iteration);  // all fields read: a bad row adds nothing
    curve.loss.push_back(loss);
    curve.avg_loss.push_back(avg);
    if (has_map) curve.validation_map.emplace_back(iteration, map);
  } catch (const std::exception&) {
    if (!line.empty()) curve.unreadable_lines.push_back(number);
  }
}

}  // namespace

LossCurve parse_loss_curve(std::istream& lines, const std::string& name) {
  LossCurve curve;
  std::string line;
  int number = 0;
  bool csv = false;
  while (std::getline(lines, line)) {
    if (number < INT_MAX) ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (number == 1 && line.rfind("iteration,images,loss,avg_loss", 0) == 0) {
      csv = true;
      curve.format = "xyolo";
      continue;
    }
    if (csv) {
      read_csv_row(line, number, curve);
      continue;
    }
    int iteration = 0;
    double loss = 0, avg = 0;
    const DarknetLine kind = read_darknet_line(line, iteration, loss, avg);
    switch (kind) {
      case DarknetLine::kDarknet:
      case DarknetLine::kAlexeyAB:
        curve.iteration.push_back(iteration);
        curve.loss.push_back(loss);
        curve.avg_loss.push_back(avg);
        curve.format = kind == DarknetLine::kAlexeyAB ? "alexeyab" : "darknet";
        break;
      case DarknetLine::kIterationLike:
        curve.unreadable_lines.push_back(number);
        break;
      case DarknetLine::kNone:
        break;
    }
  }
  if (curve.iteration.empty())
    throw std::runtime_error(name + ": no loss lines (loss.csv or Darknet training output)");
  return curve;
}

LossCurve parse_loss_curve(const std::string& text, const std::string& name) {
  std::istringstream lines(text);
  return parse_loss_curve(lines, name);
}

// Streamed: a log of any size is read line by line, never whole.
LossCurve read_loss_curve(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  return parse_loss_curve(in, path);
}

Criteria criteria_from_run(const LossCurve& run, int burn_in, double margin) {
  double at_burn_in = NAN, last = NAN;
  for (size_t i = 0; i < run.iteration.size(); ++i) {
    if (!std::isfinite(run.avg_loss[i])) continue;
    if (run.iteration[i] <= burn_in) at_burn_in = run.avg_loss[i];
    last = run.avg_loss[i];
  }
  if (run.iteration.empty() || run.iteration.back() < burn_in || !std::isfinite(at_burn_in))
    throw std::runtime_error("the known-good run does not reach the end of burn-in (iteration " +
                             std::to_string(burn_in) + ")");
  return {margin * at_burn_in, margin * last};
}

namespace {

// The learning-rate steps (Darknet's scales=.1,.1 at 80% and 90% of the plan) cut the average loss
// in a way no family fitted before them can see. Measured on 11 runs of `xyolo train` on
// robocup_ml and synthetic scenes (docs/benchmarks.md, early-abort section): the final average
// loss was 0.85-0.98 of the average loss at the first step, mean 0.91, standard deviation 0.043.
constexpr double kStepDrop = 0.91, kStepDropSd = 0.043;

// The families' clock: iterations at the full learning rate (the accumulated learning rate over
// the base rate). Darknet's burn-in ramps the rate as (t / burn_in)^power (power 4, its default and
// every cfg's here), so by its end it has given burn_in / 5 iterations' worth: the clock reads
// t - 0.8 burn_in. On the plain iteration count the families took the end of burn-in for late in
// the run and bent to a plateau too soon: on 20 finished runs judged at a third of their time
// (docs/benchmarks.md, session 5) the median error of the prediction went from +0.07 to +0.02 and
// the root mean square of error / sigma from 1.92 to 1.07 (worst -5.5 to -3.2).
constexpr double kBurnInPower = 4;

double full_rate_iterations(double iteration, int burn_in) {
  return iteration - burn_in * kBurnInPower / (kBurnInPower + 1);
}

// The interval's calibration: sigma, the spread the combination computes (each family's parameter
// covariance, the residuals' robust spread, the families' disagreement), scaled so that the root
// mean square of (final - predicted) / sigma is 1 on finished runs judged at a third of their
// time. Session 5: 0.65, on 20 runs of the old recipe (lr 0.001, burn-in 1000; docs/benchmarks.md).
// On the recipe of session 13 on (lr 0.01, burn-in 200, CIoU) that interval was too narrow: on the
// 26 predictions of bench/data/early-abort-runs/ and session 14's bases and fine-tunes
// (docs/sweep.md), the root mean square was 1.72 at 0.65 (1.87 on the 20 CIoU curves, whose
// smoother loss narrows the spread while the families still miss its late fall): 0.65 x 1.72.
constexpr double kSigmaScale = 1.12;

}  // namespace

Prediction predict_final_loss(const LossCurve& curve, int planned, int start, int first_step) {
  // With a step ahead, the families predict the loss at the step and the measured drop does the
  // rest; a step already seen is in the points (the families then fit the curve after it too).
  const bool stepped = first_step > 0 && first_step < planned && !curve.iteration.empty() &&
                       curve.iteration.back() < first_step;
  start = std::max(1, start);
  const auto clock = [start](double iteration) { return full_rate_iterations(iteration, start); };
  const double horizon = clock(stepped ? first_step : planned);
  std::vector<double> t, y;  // t on the families' clock
  int first = -1;            // the first iteration fitted
  for (size_t i = 0; i < curve.iteration.size(); ++i)
    if (curve.iteration[i] >= start && std::isfinite(curve.avg_loss[i])) {
      if (first < 0) first = curve.iteration[i];
      t.push_back(clock(curve.iteration[i])), y.push_back(curve.avg_loss[i]);
    }
  if (t.size() < 10) throw std::invalid_argument("fewer than 10 points after burn-in to fit");
  // At most 400 points, evenly spaced: a 6,000-iteration log is then judged in a few ms.
  if (t.size() > 400) {
    std::vector<double> ts, ys;
    for (size_t k = 0; k < 400; ++k) {
      const size_t i = k * (t.size() - 1) / 399;
      ts.push_back(t[i]), ys.push_back(y[i]);
    }
    t.swap(ts), y.swap(ys);
  }
  // Cross-validation: fit the first 4/5, score the last 1/5; the families are then weighted by
  // the inverse of that error, and their disagreement widens the interval (one family alone was
  // confidently wrong on noisy curves: exp3's early plateau under a pow3 truth).
  const size_t split = t.size() * 4 / 5;
  const std::vector<double> t_fit(t.begin(), t.begin() + split),
      y_fit(y.begin(), y.begin() + split);
  struct Candidate {
    Family family;
    double weight;
    Fit fit;
  };
  std::vector<Candidate> candidates;
  for (Family f : kFamilies) {
    const Fit partial = fit(f, t_fit, y_fit);
    if (!partial.ok) continue;
    double error = 0;
    for (size_t i = split; i < t.size(); ++i)
      error += std::fabs(family_value(f, partial.p, t[i]) - y[i]);
    error /= double(t.size() - split);
    const Fit full = fit(f, t, y, partial.p);
    if (!full.ok) continue;
    candidates.push_back({f, 1 / std::max(1e-12, error), full});
  }
  if (candidates.empty()) throw std::invalid_argument("no learning-curve family fits these points");
  double total = 0;
  for (const Candidate& c : candidates) total += c.weight;
  // The combination at t (the families' clock): the weighted mean, and a variance of each
  // family's own (parameters and residual spread) plus their disagreement.
  const auto combined = [&](double at, double& mid, double& variance) {
    mid = 0, variance = 0;
    for (const Candidate& c : candidates)
      mid += c.weight / total * family_value(c.family, c.fit.p, at);
    for (const Candidate& c : candidates) {
      const double m = family_value(c.family, c.fit.p, at);
      const double v =
          c.fit.prediction_variance(c.family, at) + c.fit.residual_sigma * c.fit.residual_sigma;
      variance += c.weight / total * (v + (m - mid) * (m - mid));
    }
  };
  Prediction p;
  double variance;
  combined(horizon, p.mid, variance);
  const Candidate* best = &candidates[0];
  for (const Candidate& c : candidates)
    if (c.weight > best->weight) best = &c;
  p.family = family_name(best->family);  // the heavier one
  if (stepped) {  // X * D with D independent of X: var = D^2 var X + X^2 var D (+ var X var D)
    const double at_step = p.mid, var_step = variance, var_drop = kStepDropSd * kStepDropSd;
    p.mid = at_step * kStepDrop;
    variance =
        kStepDrop * kStepDrop * var_step + at_step * at_step * var_drop + var_step * var_drop;
  }
  p.sigma = kSigmaScale * std::sqrt(variance);
  p.low = p.mid - 1.96 * p.sigma, p.high = p.mid + 1.96 * p.sigma;
  for (int k = 0; k <= 100; ++k) {  // the same combination along the way, for plots
    const double iteration = first + double(planned - first) * k / 100, at = clock(iteration);
    if (stepped && iteration >= first_step) {  // after the step: the predicted level
      p.band.push_back({iteration, p.mid, p.low, p.high});
      continue;
    }
    double mid, var;
    combined(at, mid, var);
    const double sigma = kSigmaScale * std::sqrt(var);
    p.band.push_back({iteration, mid, mid - 1.96 * sigma, mid + 1.96 * sigma});
  }
  return p;
}

namespace {

// The second signal: every validation mAP after burn-in still "zero" (below 0.1%: an untrained
// detector's boxes hit a truth now and then by chance), at least two of them, at a third of the
// plan or later. Two, because one evaluation right after burn-in can be zero on a run that
// succeeds (the synthetic xYOLO/4 run: 0.08% at iteration 366, final loss 1.17).
bool detects_nothing(const LossCurve& curve, int planned, int burn_in) {
  constexpr double kNoDetection = 1e-3;
  int zeros = 0;
  for (const auto& [iteration, map] : curve.validation_map) {
    if (iteration <= burn_in) continue;
    if (map >= kNoDetection) return false;
    ++zeros;
  }
  const int seen = curve.iteration.empty() ? 0 : curve.iteration.back();
  return zeros >= 2 && seen >= std::max(burn_in, planned / 3);
}

// The paper's rule on the loss alone.
Verdict judge_loss(const LossCurve& curve, int planned, int burn_in, const Criteria& criteria,
                   double confidence, int first_step) {
  Verdict v;
  v.iterations_seen = curve.iteration.empty() ? 0 : curve.iteration.back();
  for (size_t i = 0; i < curve.avg_loss.size(); ++i)
    if (!std::isfinite(curve.avg_loss[i]) || !std::isfinite(curve.loss[i]) ||
        curve.avg_loss[i] > 1e6) {
      v.verdict = "abort", v.probability = 1;
      v.reason = "the loss is NaN or diverges at iteration " + std::to_string(curve.iteration[i]);
      return v;
    }
  if (v.iterations_seen < burn_in) {
    v.verdict = "uncertain";
    v.reason = "still in burn-in (" + std::to_string(v.iterations_seen) + " of " +
               std::to_string(burn_in) + " iterations): no verdict yet";
    return v;
  }
  const auto end = std::lower_bound(curve.iteration.begin(), curve.iteration.end(), burn_in);
  v.loss_at_burn_in_end = curve.avg_loss[size_t(
      std::min<ptrdiff_t>(end - curve.iteration.begin(), ptrdiff_t(curve.iteration.size()) - 1))];
  if (!(v.loss_at_burn_in_end < criteria.burn_in_loss)) {
    v.verdict = "abort", v.probability = 1;
    v.reason = "average loss " + std::to_string(v.loss_at_burn_in_end) +
               " at the end of burn-in is not below " + std::to_string(criteria.burn_in_loss);
    return v;
  }
  try {
    v.prediction = predict_final_loss(curve, planned, burn_in, first_step);
  } catch (const std::invalid_argument& e) {
    v.verdict = "uncertain";
    v.reason = std::string("too short to predict: ") + e.what();
    return v;
  }
  const double z = (criteria.final_loss - v.prediction.mid) / std::max(1e-12, v.prediction.sigma);
  const double success = 0.5 * std::erfc(-z / std::sqrt(2.0));
  if (success >= confidence) {
    v.verdict = "continue", v.probability = success;
  } else if (1 - success >= confidence) {
    v.verdict = "abort", v.probability = 1 - success;
  } else {
    v.verdict = "uncertain", v.probability = std::max(success, 1 - success);
  }
  v.reason = "predicted final average loss " + std::to_string(v.prediction.mid) + " (" +
             v.prediction.family +
             (first_step > 0 && first_step < planned && v.iterations_seen < first_step
                  ? " to the learning-rate step at " + std::to_string(first_step) +
                        ", then the measured drop x" + std::to_string(kStepDrop).substr(0, 4)
                  : std::string()) +
             "), criterion " + std::to_string(criteria.final_loss);
  return v;
}

}  // namespace

Verdict judge(const LossCurve& curve, int planned, int burn_in, const Criteria& criteria,
              double confidence, int first_step) {
  Verdict v = judge_loss(curve, planned, burn_in, criteria, confidence, first_step);
  if (v.verdict != "abort" && detects_nothing(curve, planned, burn_in)) {
    v.verdict = "abort", v.probability = 1;
    v.reason = "validation mAP@0.5 is still below 0.1% at iteration " +
               std::to_string(v.iterations_seen) + ", after burn-in: the network detects nothing";
  }
  return v;
}

}  // namespace xyolo::train
