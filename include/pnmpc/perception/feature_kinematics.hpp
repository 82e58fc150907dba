// Feature position and velocity in the camera frame as functions of the vehicle state, with
// their Jacobians in the tangent state dx = [dp dtheta dv domega] (attitude perturbed on the
// right, q <- q ⊗ Exp(dtheta)). These are the s_k of (5), (7g)-(7h) and the inputs of the
// perception terms (6); the controller chains them into its residuals and constraints.
//
// With R = R(q) (body -> world), r = R^T (p_M - p) the feature in the body frame:
//   s     = R_BC^T (r - p_BC)
//   s_dot = R_BC^T ( -omega x r + R^T (v_M - v) )  ( = -v_c - omega_c x s when v_M = 0 )
//
// The functions are templates with an unused defaulted parameter (`template <int = 0>`) so that
// only a unit that calls one compiles its Eigen expressions: as inline functions they cost every
// unit that included this header ~4 CPU-s of GCC -O2 (5.4 of its 7.7 s were instantiation).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pnmpc/perception/camera.hpp"
#include "pnmpc/perception/detail/so3_kernels.hpp"

namespace pnmpc {

/// Size of the vehicle tangent state the Jacobians below are taken in: [dp dtheta dv domega].
inline constexpr int kFeatureTangentDim = 12;
using FeatureStateJacobian = Eigen::Matrix<double, 3, kFeatureTangentDim>;

/// Rotation body -> world of a Hamilton unit quaternion stored [w x y z].
template <int = 0>
Eigen::Matrix3d rotationFromWxyz(const Eigen::Vector4d& q_wxyz) noexcept {
  return Eigen::Quaterniond(q_wxyz(0), q_wxyz(1), q_wxyz(2), q_wxyz(3))
      .normalized()
      .toRotationMatrix();
}

/// s = R_BC^T (R^T (p_M - p) - p_BC). J_s_x (optional): 3x12 in [dp dtheta dv domega]
/// (the velocity columns are zero); J_s_pM (optional): 3x3 in the world feature position.
template <int = 0>
Eigen::Vector3d featureInCamera(const CameraExtrinsics& ext, const Eigen::Vector3d& p,
                                const Eigen::Matrix3d& R, const Eigen::Vector3d& p_M,
                                FeatureStateJacobian* J_s_x = nullptr,
                                Eigen::Matrix3d* J_s_pM = nullptr) noexcept {
  const Eigen::Vector3d r = R.transpose() * (p_M - p);
  const Eigen::Vector3d s = ext.R_BC.transpose() * (r - ext.p_BC);
  if (J_s_x != nullptr) {
    const Eigen::Matrix3d Rct_Rt = ext.R_BC.transpose() * R.transpose();
    J_s_x->setZero();
    J_s_x->block<3, 3>(0, 0) = -Rct_Rt;
    J_s_x->block<3, 3>(0, 3).noalias() = ext.R_BC.transpose() * detail::hat3(r);
  }
  if (J_s_pM != nullptr) J_s_pM->noalias() = ext.R_BC.transpose() * R.transpose();
  return s;
}

/// Feature position s and velocity s_dot in the camera frame for a vehicle at (p, R, v, omega)
/// (v in the world frame, omega in the body frame) and a world feature at p_M moving with v_M
/// (zero for a static marker). Jacobians (optional) are 3x12 in [dp dtheta dv domega].
template <int = 0>
void featureKinematics(const CameraExtrinsics& ext, const Eigen::Vector3d& p,
                       const Eigen::Matrix3d& R, const Eigen::Vector3d& v,
                       const Eigen::Vector3d& omega, const Eigen::Vector3d& p_M,
                       const Eigen::Vector3d& v_M, Eigen::Vector3d& s, Eigen::Vector3d& s_dot,
                       FeatureStateJacobian* J_s_x = nullptr,
                       FeatureStateJacobian* J_sdot_x = nullptr) noexcept {
  const Eigen::Matrix3d Rt = R.transpose();
  const Eigen::Matrix3d Rct = ext.R_BC.transpose();
  const Eigen::Vector3d r = Rt * (p_M - p);
  const Eigen::Vector3d w = Rt * (v_M - v);
  s.noalias() = Rct * (r - ext.p_BC);
  s_dot.noalias() = Rct * (w - omega.cross(r));
  if (J_s_x != nullptr) {
    J_s_x->setZero();
    J_s_x->block<3, 3>(0, 0).noalias() = -Rct * Rt;
    J_s_x->block<3, 3>(0, 3).noalias() = Rct * detail::hat3(r);
  }
  if (J_sdot_x != nullptr) {
    const Eigen::Matrix3d W = detail::hat3(omega);
    const Eigen::Matrix3d Rct_Rt = Rct * Rt;
    J_sdot_x->block<3, 3>(0, 0).noalias() = Rct * W * Rt;
    J_sdot_x->block<3, 3>(0, 3).noalias() = Rct * (detail::hat3(w) - W * detail::hat3(r));
    J_sdot_x->block<3, 3>(0, 6) = -Rct_Rt;
    J_sdot_x->block<3, 3>(0, 9).noalias() = Rct * detail::hat3(r);
  }
}

/// The same for a Hamilton unit quaternion q (body -> world), the perturbation being
/// q <- q ⊗ Exp(dtheta). Eigen::Quaterniond(w, x, y, z) takes the [w x y z] order.
template <int = 0>
void featureKinematics(const CameraExtrinsics& ext, const Eigen::Vector3d& p,
                       const Eigen::Quaterniond& q, const Eigen::Vector3d& v,
                       const Eigen::Vector3d& omega, const Eigen::Vector3d& p_M,
                       const Eigen::Vector3d& v_M, Eigen::Vector3d& s, Eigen::Vector3d& s_dot,
                       FeatureStateJacobian* J_s_x = nullptr,
                       FeatureStateJacobian* J_sdot_x = nullptr) noexcept {
  featureKinematics(ext, p, q.normalized().toRotationMatrix(), v, omega, p_M, v_M, s, s_dot, J_s_x,
                    J_sdot_x);
}

/// Camera twist in the camera frame from the vehicle state:
///   v_c = R_BC^T (R^T v + omega x p_BC),  omega_c = R_BC^T omega.
/// These are the u_EKF of (9b). J_vc_x, J_wc_x (optional): 3x12 in [dp dtheta dv domega],
/// used to turn the estimator's state covariance into Sigma_u.
template <int = 0>
void cameraTwist(const CameraExtrinsics& ext, const Eigen::Matrix3d& R, const Eigen::Vector3d& v,
                 const Eigen::Vector3d& omega, Eigen::Vector3d& v_c, Eigen::Vector3d& omega_c,
                 FeatureStateJacobian* J_vc_x = nullptr,
                 FeatureStateJacobian* J_wc_x = nullptr) noexcept {
  const Eigen::Matrix3d Rct = ext.R_BC.transpose();
  const Eigen::Vector3d vb = R.transpose() * v;
  v_c.noalias() = Rct * (vb + omega.cross(ext.p_BC));
  omega_c.noalias() = Rct * omega;
  if (J_vc_x != nullptr) {
    J_vc_x->setZero();
    J_vc_x->block<3, 3>(0, 3).noalias() = Rct * detail::hat3(vb);
    J_vc_x->block<3, 3>(0, 6).noalias() = Rct * R.transpose();
    J_vc_x->block<3, 3>(0, 9).noalias() = -Rct * detail::hat3(ext.p_BC);
  }
  if (J_wc_x != nullptr) {
    J_wc_x->setZero();
    J_wc_x->block<3, 3>(0, 9) = Rct;
  }
}

/// Sigma_u of (9b) from the vehicle estimator's covariance P_x of [dp dtheta dv domega]
/// (12x12): Sigma_u = J P_x J^T with J = d[v_c; omega_c]/dx at (R, v, omega).
template <int = 0>
void cameraTwistCovariance(const CameraExtrinsics& ext, const Eigen::Matrix3d& R,
                           const Eigen::Vector3d& v, const Eigen::Vector3d& omega,
                           const Eigen::Matrix<double, 12, 12>& P_x,
                           Eigen::Matrix<double, 6, 6>& Sigma_u) noexcept {
  Eigen::Vector3d v_c, omega_c;
  FeatureStateJacobian J_v, J_w;
  cameraTwist(ext, R, v, omega, v_c, omega_c, &J_v, &J_w);
  Eigen::Matrix<double, 6, 12> J;
  J.topRows<3>() = J_v;
  J.bottomRows<3>() = J_w;
  const Eigen::Matrix<double, 6, 12> JP = J * P_x;
  Sigma_u.noalias() = JP * J.transpose();
  Sigma_u = 0.5 * (Sigma_u + Sigma_u.transpose()).eval();
}

/// Pose of a world marker (p_WM, R_WM) in the camera frame for the vehicle at (p, R):
/// t_CM = s of featureInCamera, R_CM = R_BC^T R^T R_WM. What the synthetic camera renders.
template <int = 0>
void markerPoseInCamera(const CameraExtrinsics& ext, const Eigen::Vector3d& p,
                        const Eigen::Matrix3d& R, const Eigen::Vector3d& p_WM,
                        const Eigen::Matrix3d& R_WM, Eigen::Matrix3d& R_CM,
                        Eigen::Vector3d& t_CM) noexcept {
  t_CM = featureInCamera(ext, p, R, p_WM);
  R_CM.noalias() = ext.R_BC.transpose() * (R.transpose() * R_WM);
}

/// Inverse of featureInCamera: the world position p_M = p + R (p_BC + R_BC s) of a feature seen
/// at s, the step that turns the EKF estimate into the OCP's world feature parameter. J_pM_s
/// (optional) is R R_BC, so the position covariance maps as J Sigma_s J^T.
template <int = 0>
Eigen::Vector3d featureInWorld(const CameraExtrinsics& ext, const Eigen::Vector3d& p,
                               const Eigen::Matrix3d& R, const Eigen::Vector3d& s,
                               Eigen::Matrix3d* J_pM_s = nullptr) noexcept {
  if (J_pM_s != nullptr) J_pM_s->noalias() = R * ext.R_BC;
  return p + R * (ext.p_BC + ext.R_BC * s);
}

/// World velocity v_M = R R_BC m of a target whose own velocity is m in the camera frame (the
/// second half of the constant-velocity EKF state), for the OCP's moving-feature prediction.
template <int = 0>
Eigen::Vector3d featureVelocityInWorld(const CameraExtrinsics& ext, const Eigen::Matrix3d& R,
                                       const Eigen::Vector3d& m) noexcept {
  return R * (ext.R_BC * m);
}

}  // namespace pnmpc
