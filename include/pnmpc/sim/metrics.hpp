// Run metrics of a closed-loop simulation (the summary.json contract of DESIGN.md), accumulated
// one control step at a time so that they can be checked on a synthetic log.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "pnmpc/core/status.hpp"

namespace pnmpc::sim {

/// Per pair and step: the true geometry and the pixel errors of the three feature filters.
struct PairRecord {
  double fov_violation = std::numeric_limits<double>::infinity();  ///< from the true s
  /// |pix(s_est) - pix(s_true)| [px] of the EKF fed with Sigma_M of (13), with a constant
  /// isotropic covariance, and with the full marginal; NaN when not evaluated this step.
  double reproj_paper = std::numeric_limits<double>::quiet_NaN();
  double reproj_isotropic = std::numeric_limits<double>::quiet_NaN();
  double reproj_marginal = std::numeric_limits<double>::quiet_NaN();
};

struct StepRecord {
  double position_error = 0.0;  ///< |p_true - p_ref| [m]
  double solve_time_us = 0.0;
  bool failure = false;
  bool softened = false;
  bool recovering = false;       ///< a pair's visibility was being recovered (funnel)
  std::optional<StepKind> kind;  ///< the NMPC's kind of step (none for the baseline)
  RiccatiDecline decline = RiccatiDecline::None;  ///< why it condensed
  std::vector<PairRecord> pairs;
};

/// Mean and standard deviation (population) of the finite samples.
struct MeanStd {
  double mean = std::numeric_limits<double>::quiet_NaN();
  double std = std::numeric_limits<double>::quiet_NaN();
  long count = 0;
};

struct Percentiles {
  double p50 = 0.0, p95 = 0.0, p99 = 0.0, max = 0.0;
};

/// The steps of one StepKind: how many, and their solve times.
struct KindSummary {
  long steps = 0;
  Percentiles solve_time_us;
};

/// Index of a StepKind in Summary::kinds (kNumStepKinds of them, core/status.hpp), and of a
/// RiccatiDecline in Summary::declines (kNumRiccatiDeclines).
constexpr int kindIndex(StepKind k) noexcept { return static_cast<int>(k); }
constexpr StepKind kindAt(int i) noexcept { return static_cast<StepKind>(i); }
constexpr RiccatiDecline declineAt(int i) noexcept { return static_cast<RiccatiDecline>(i); }

struct PairSummary {
  double fov_max_violation = -std::numeric_limits<double>::infinity();
  double visible_fraction = 0.0;
  MeanStd reproj_paper, reproj_isotropic, reproj_marginal;
};

struct Summary {
  long steps = 0;
  double fov_max_violation = -std::numeric_limits<double>::infinity();
  double visible_fraction = 0.0;  ///< over steps and pairs
  double thrust_bound_violation = 0.0;
  double rate_bound_violation = 0.0;
  long thrust_violation_steps = 0, rate_violation_steps = 0;
  double position_rmse = 0.0;
  Percentiles solve_time_us;
  long qp_failures = 0;
  long softened_steps = 0;
  long recovery_steps = 0;  ///< steps with a pair in visibility recovery
  /// Per StepKind (kindIndex): empty when no step reported a kind (the baseline).
  std::vector<KindSummary> kinds;
  /// Steps that condensed (kind qp) by RiccatiDecline, index its value (None: not counted);
  /// empty as kinds is.
  std::vector<long> declines;
  std::vector<PairSummary> pairs;
};

/// Nearest-rank percentile (q in [0, 1]) of v (sorted in place).
inline double percentile(std::vector<double>& v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double r = std::ceil(q * static_cast<double>(v.size()));
  const std::size_t k = static_cast<std::size_t>(std::clamp(r, 1.0, static_cast<double>(v.size())));
  return v[k - 1];
}

/// p50, p95, p99 and the largest of v (sorted in place; all 0 when v is empty).
inline Percentiles percentiles(std::vector<double>& v) {
  Percentiles p;
  p.p50 = percentile(v, 0.50);
  p.p95 = percentile(v, 0.95);
  p.p99 = percentile(v, 0.99);
  p.max = v.empty() ? 0.0 : v.back();
  return p;
}

/// Invariant: every added record has the same number of pairs.
class MetricsAccumulator {
 public:
  explicit MetricsAccumulator(int num_pairs) : pairs_(num_pairs) {}

  void add(const StepRecord& r) {
    ++steps_;
    sq_pos_ += r.position_error * r.position_error;
    times_.push_back(r.solve_time_us);
    if (r.kind) kind_times_[kindIndex(*r.kind)].push_back(r.solve_time_us);
    if (r.kind == StepKind::Qp) ++declines_[static_cast<std::size_t>(r.decline)];
    failures_ += r.failure ? 1 : 0;
    softened_ += r.softened ? 1 : 0;
    recovering_ += r.recovering ? 1 : 0;
    for (std::size_t j = 0; j < pairs_.size() && j < r.pairs.size(); ++j) {
      Acc& a = pairs_[j];
      const PairRecord& p = r.pairs[j];
      a.max_violation = std::max(a.max_violation, p.fov_violation);
      a.visible += p.fov_violation <= 0.0 ? 1 : 0;
      a.paper.add(p.reproj_paper);
      a.iso.add(p.reproj_isotropic);
      a.marg.add(p.reproj_marginal);
    }
  }

  Summary summary(double thrust_violation, double rate_violation, long thrust_steps,
                  long rate_steps) const {
    Summary s;
    s.steps = steps_;
    s.thrust_bound_violation = thrust_violation;
    s.rate_bound_violation = rate_violation;
    s.thrust_violation_steps = thrust_steps;
    s.rate_violation_steps = rate_steps;
    s.position_rmse = steps_ > 0 ? std::sqrt(sq_pos_ / static_cast<double>(steps_)) : 0.0;
    std::vector<double> t = times_;
    s.solve_time_us = percentiles(t);
    const bool any_kind = std::any_of(kind_times_.begin(), kind_times_.end(),
                                      [](const std::vector<double>& v) { return !v.empty(); });
    if (any_kind) {
      for (const std::vector<double>& v : kind_times_) {
        KindSummary k;
        k.steps = static_cast<long>(v.size());
        t = v;
        k.solve_time_us = percentiles(t);
        s.kinds.push_back(k);
      }
      s.declines.assign(declines_.begin(), declines_.end());
    }
    s.qp_failures = failures_;
    s.softened_steps = softened_;
    s.recovery_steps = recovering_;
    long visible = 0;
    for (const Acc& a : pairs_) {
      PairSummary p;
      p.fov_max_violation = a.max_violation;
      p.visible_fraction = steps_ > 0 ? static_cast<double>(a.visible) / steps_ : 0.0;
      p.reproj_paper = a.paper.result();
      p.reproj_isotropic = a.iso.result();
      p.reproj_marginal = a.marg.result();
      s.fov_max_violation = std::max(s.fov_max_violation, a.max_violation);
      visible += a.visible;
      s.pairs.push_back(p);
    }
    const long denom = steps_ * static_cast<long>(pairs_.size());
    s.visible_fraction = denom > 0 ? static_cast<double>(visible) / denom : 0.0;
    return s;
  }

 private:
  struct Moments {
    double sum = 0.0, sq = 0.0;
    long n = 0;
    void add(double x) {
      if (!std::isfinite(x)) return;
      sum += x;
      sq += x * x;
      ++n;
    }
    MeanStd result() const {
      MeanStd m;
      m.count = n;
      if (n > 0) {
        m.mean = sum / n;
        m.std = std::sqrt(std::max(0.0, sq / n - m.mean * m.mean));
      }
      return m;
    }
  };
  struct Acc {
    double max_violation = -std::numeric_limits<double>::infinity();
    long visible = 0;
    Moments paper, iso, marg;
  };

  std::vector<Acc> pairs_;
  long steps_ = 0, failures_ = 0, softened_ = 0, recovering_ = 0;
  double sq_pos_ = 0.0;
  std::vector<double> times_;
  std::array<std::vector<double>, kNumStepKinds> kind_times_;
  std::array<long, kNumRiccatiDeclines> declines_{};
};

}  // namespace pnmpc::sim
