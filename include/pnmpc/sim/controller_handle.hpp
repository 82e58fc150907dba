// The run-time interface the simulator drives a controller through. pnmpc-sim picks one of the
// compiled PerceptiveController<N, P, H, Rates> configurations at run time (perceptive_adapter.hpp)
// or the non-perceptive baseline (baseline_controller.hpp) and talks to it only through this.
#pragma once

#include <Eigen/Core>
#include <optional>

#include "pnmpc/core/so3.hpp"
#include "pnmpc/core/status.hpp"

namespace pnmpc::sim {

/// One reference sample of the output map (6): position, attitude, their rates and
/// accelerations (a world frame, omega and omega_dot body frame).
struct ReferenceSample {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  Quat q = quatIdentity();
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();
  Eigen::Vector3d omega_dot = Eigen::Vector3d::Zero();
};

/// What one control step reported.
struct StepReport {
  const char* status = "NotRun";  ///< the controller's status name
  bool failure = false;           ///< true when the plan was not updated (QP infeasible/failure)
  bool softened = false;          ///< FoV constraints relaxed by slacks
  bool recovering = false;        ///< a pair's visibility recovered through a funnel
  double solve_time_us = 0.0;     ///< prepare + feedback wall time
  double feedback_time_us = 0.0;  ///< measurement-to-command latency
  int qp_iterations = 0;
  double slack_total = 0.0;
  std::optional<StepKind> kind;  ///< how the NMPC found its step (none for the baseline)
  RiccatiDecline decline = RiccatiDecline::None;  ///< why it condensed (kind qp)
};

/// Invariant: sizes (rotors, pairs, horizon) are fixed for the lifetime of the handle; states
/// are the GTMR's stored state [p q v omega gamma] of size 13 + rotors.
class ControllerHandle {
 public:
  virtual ~ControllerHandle() = default;
  virtual int numRotors() const noexcept = 0;
  virtual int numPairs() const noexcept = 0;
  virtual int horizon() const noexcept = 0;  ///< N; references are set for k = 0..N
  virtual double dt() const noexcept = 0;    ///< shooting interval
  virtual const char* name() const noexcept = 0;

  virtual void reset(const Eigen::VectorXd& x) = 0;
  virtual void setReference(int k, const ReferenceSample& r) = 0;
  virtual void setFeatureWorld(int j, const Eigen::Vector3d& p_world,
                               const Eigen::Vector3d& v_world) = 0;
  virtual void setFeatureFromCamera(int j, const Eigen::Vector3d& s_camera,
                                    const Eigen::VectorXd& x, const Eigen::Vector3d& v_world) = 0;
  virtual void setPairActive(int j, bool active) = 0;
  /// One full control step (prepare + feedback) from the state estimate x.
  virtual StepReport step(const Eigen::VectorXd& x) = 0;
  /// u_0 = thrust rates of the last step (size = rotors).
  virtual Eigen::VectorXd command() const = 0;
};

}  // namespace pnmpc::sim
