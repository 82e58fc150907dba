// log.csv (one row per control step) and summary.json of a simulation run. Column names are
// documented in docs/scenarios.md ("Outputs") and read by scripts/plot_sim.py.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <iomanip>
#include <limits>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "pnmpc/sim/controller_handle.hpp"
#include "pnmpc/sim/metrics.hpp"

namespace pnmpc::sim {

struct PairLog {
  Eigen::Vector3d s_true = Eigen::Vector3d::Zero(), s_est = Eigen::Vector3d::Zero();
  Eigen::Vector3d s_meas = Eigen::Vector3d::Zero();
  bool measured = false, active = false;
  double fov_violation = 0.0, c_beta = 0.0, c_beta_min = 0.0;
  double reproj_paper = std::numeric_limits<double>::quiet_NaN();
  Eigen::Vector3d marker_world = Eigen::Vector3d::Zero(),
                  marker_est_world = Eigen::Vector3d::Zero();
};

struct StepLog {
  double t = 0.0;
  Eigen::VectorXd x, x_est, u, u_lo, u_hi;
  ReferenceSample ref;
  StepReport report;
};

/// Invariant: the header is written once, before the first row; rows have its column count.
class SimLog {
 public:
  SimLog(std::ostream* out, int num_rotors, int num_pairs)
      : out_(out), n_(num_rotors), P_(num_pairs) {
    if (out_ == nullptr) return;
    std::vector<std::string> c = {"t"};
    auto add = [&](const std::string& pre, const std::vector<std::string>& names) {
      for (const std::string& s : names) c.push_back(pre + s);
    };
    const std::vector<std::string> xyz = {"x", "y", "z"}, wxyz = {"qw", "qx", "qy", "qz"};
    add("", xyz);
    add("", wxyz);
    add("v", xyz);
    add("w", xyz);
    add("est_", xyz);
    add("est_", wxyz);
    add("ref_", xyz);
    add("ref_", wxyz);
    for (const char* k : {"u", "gamma", "u_lo", "u_hi"})
      for (int i = 0; i < n_; ++i) c.push_back(std::string(k) + std::to_string(i));
    for (int j = 0; j < P_; ++j) {
      const std::string p = "p" + std::to_string(j) + "_";
      for (const char* k : {"s_true_", "s_est_", "s_meas_"}) add(p + k, xyz);
      for (const char* k :
           {"measured", "active", "fov_violation", "c_beta", "c_beta_min", "reproj_px"})
        c.push_back(p + k);
      add(p + "marker_", xyz);
      add(p + "marker_est_", xyz);
    }
    for (const char* k :
         {"status", "failure", "softened", "solve_us", "feedback_us", "qp_iter", "step_kind"})
      c.push_back(k);
    for (std::size_t i = 0; i < c.size(); ++i) *out_ << (i ? "," : "") << c[i];
    *out_ << "\n" << std::setprecision(9);
  }

  void write(const StepLog& s, const std::vector<PairLog>& pairs) {
    if (out_ == nullptr) return;
    std::ostream& o = *out_;
    o << s.t;
    auto vec = [&](const auto& v) {
      for (Eigen::Index i = 0; i < v.size(); ++i) num(v(i));
    };
    vec(s.x.head(13));
    vec(s.x_est.head(3));
    vec(s.x_est.segment(3, 4));
    vec(s.ref.p);
    vec(s.ref.q);
    vec(s.u);
    vec(s.x.tail(n_));
    vec(s.u_lo);
    vec(s.u_hi);
    for (const PairLog& p : pairs) {
      vec(p.s_true);
      vec(p.s_est);
      if (p.measured)
        vec(p.s_meas);
      else
        o << ",nan,nan,nan";
      o << "," << int(p.measured) << "," << int(p.active);
      num(p.fov_violation);
      num(p.c_beta);
      num(p.c_beta_min);
      num(p.reproj_paper);
      vec(p.marker_world);
      vec(p.marker_est_world);
    }
    o << "," << s.report.status << "," << int(s.report.failure) << "," << int(s.report.softened);
    num(s.report.solve_time_us);
    num(s.report.feedback_time_us);
    o << "," << s.report.qp_iterations << "," << (s.report.kind ? toString(*s.report.kind) : "none")
      << "\n";
  }

 private:
  void num(double v) {
    if (std::isfinite(v))
      *out_ << "," << v;
    else
      *out_ << "," << (std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf"));
  }

  std::ostream* out_;
  int n_, P_;
};

namespace detail {
inline nlohmann::json finiteOrNull(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}
inline nlohmann::json percentilesJson(const Percentiles& p) {
  return {{"p50", p.p50}, {"p95", p.p95}, {"p99", p.p99}, {"max", p.max}};
}
inline nlohmann::json meanStd(const MeanStd& m) {
  return {{"mean", finiteOrNull(m.mean)}, {"std", finiteOrNull(m.std)}, {"samples", m.count}};
}
}  // namespace detail

/// summary.json: the DESIGN.md contract plus per-pair details. Non-finite numbers become null
/// (JSON has no infinity): a null fov_max_violation means a feature went behind its camera.
inline nlohmann::json summaryJson(const Summary& s) {
  using detail::finiteOrNull;
  nlohmann::json j;
  j["steps"] = s.steps;
  j["fov_max_violation"] = finiteOrNull(s.fov_max_violation);
  j["visible_fraction"] = s.visible_fraction;
  j["thrust_bound_violation"] = s.thrust_bound_violation;
  j["rate_bound_violation"] = s.rate_bound_violation;
  j["thrust_violation_steps"] = s.thrust_violation_steps;
  j["rate_violation_steps"] = s.rate_violation_steps;
  j["position_rmse"] = s.position_rmse;
  j["solve_time_us"] = detail::percentilesJson(s.solve_time_us);
  j["qp_failures"] = s.qp_failures;
  j["softened_steps"] = s.softened_steps;
  j["recovery_steps"] = s.recovery_steps;
  if (!s.kinds.empty()) {
    nlohmann::json k = nlohmann::json::object();
    for (int i = 0; i < kNumStepKinds; ++i) {
      const KindSummary& ks = s.kinds[static_cast<std::size_t>(i)];
      k[toString(kindAt(i))] = {{"steps", ks.steps},
                                {"solve_time_us", detail::percentilesJson(ks.solve_time_us)}};
    }
    j["step_kinds"] = k;
    nlohmann::json d = nlohmann::json::object();
    for (int i = 1; i < kNumRiccatiDeclines; ++i)
      d[toString(declineAt(i))] = s.declines[static_cast<std::size_t>(i)];
    j["riccati_declines"] = d;
  }
  j["features"] = nlohmann::json::array();
  for (const PairSummary& p : s.pairs) {
    j["features"].push_back({{"fov_max_violation", finiteOrNull(p.fov_max_violation)},
                             {"visible_fraction", p.visible_fraction},
                             {"reprojection_error_px",
                              {{"with_covariance", detail::meanStd(p.reproj_paper)},
                               {"isotropic", detail::meanStd(p.reproj_isotropic)},
                               {"full_marginal", detail::meanStd(p.reproj_marginal)}}}});
  }
  return j;
}

}  // namespace pnmpc::sim
