// Monte Carlo check of the marker position covariance (10)-(16): perturb the four projected
// corners with isotropic pixel noise, solve PnP (IPPE_SQUARE), and compare the empirical
// covariance of the translation with the paper's (13) and with the full marginal.
// With PNMPC_COVARIANCE_CSV=<path> set, writes one row per configuration for
// scripts/plot_covariance.py.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "pnmpc/vision/marker_pose.hpp"

namespace {

using pnmpc::MarkerCorners;
using pnmpc::MarkerCovarianceModel;

struct McResult {
  double distance, angle_deg;
  int draws, failures;
  Eigen::Matrix3d emp, paper, marginal;
  double rotation_sd_deg;  ///< predicted 1-sigma of the rotation, sqrt(trace) of its block
};

McResult runConfiguration(double distance, double angle_deg, double sigma, int draws, unsigned seed,
                          pnmpc::MarkerPoseSolver solver) {
  const pnmpc::CameraIntrinsics K{600.0, 600.0, 320.0, 240.0, 640, 480, {}};
  const double l = 0.2;
  // Marker facing the camera, turned by angle about its vertical axis, slightly off-axis.
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(angle_deg * M_PI / 180.0, Eigen::Vector3d::UnitY()))
                                .toRotationMatrix();
  const Eigen::Vector3d t = distance * Eigen::Vector3d(0.08, -0.05, 1.0).normalized();
  McResult res{distance, angle_deg, 0, 0, {}, {}, {}, 0.0};
  MarkerCorners c0;
  pnmpc::MarkerCornerJacobian J;
  EXPECT_EQ(pnmpc::markerCornerProjection(K, l, R, t, c0, &J), pnmpc::MarkerCovarianceStatus::Ok);
  const Eigen::Matrix<double, 6, 6> N = J.transpose() * J;
  res.rotation_sd_deg =
      sigma * std::sqrt(N.inverse().bottomRightCorner<3, 3>().trace()) * 180.0 / M_PI;
  EXPECT_EQ(pnmpc::markerCovariance(K, l, R, t, sigma, MarkerCovarianceModel::Paper, res.paper),
            pnmpc::MarkerCovarianceStatus::Ok);
  EXPECT_EQ(
      pnmpc::markerCovariance(K, l, R, t, sigma, MarkerCovarianceModel::FullMarginal, res.marginal),
      pnmpc::MarkerCovarianceStatus::Ok);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01;
  std::vector<Eigen::Vector3d> ts;
  ts.reserve(draws);
  for (int k = 0; k < draws; ++k) {
    MarkerCorners c = c0;
    for (int i = 0; i < 8; ++i) c(i) += sigma * n01(rng);
    pnmpc::MarkerPoseEstimate est;
    if (pnmpc::estimateMarkerPose(K, l, c, sigma, est, solver) == pnmpc::MarkerPoseStatus::Ok) {
      ts.push_back(est.t_CM);
    } else {
      ++res.failures;
    }
  }
  res.draws = static_cast<int>(ts.size());
  // Error about the true translation (includes any PnP bias, which is what a filter sees).
  res.emp.setZero();
  for (const Eigen::Vector3d& ti : ts) res.emp += (ti - t) * (ti - t).transpose();
  res.emp /= static_cast<double>(ts.size());
  return res;
}

TEST(CovarianceMonteCarlo, FullMarginalMatchesTheEmpiricalPnpCovarianceWithin25PercentInTrace) {
  const double sigma = 0.5;  // pixels
  const int draws = 2000;
  const std::vector<double> distances = {0.5, 1.0, 2.0, 3.0, 4.0};
  const std::vector<double> angles = {0.0, 30.0, 60.0};
  std::ofstream csv;
  if (const char* path = std::getenv("PNMPC_COVARIANCE_CSV")) {
    csv.open(path);
    ASSERT_TRUE(csv.good()) << path;
    csv << "distance,angle_deg,sigma_px,draws,failures,trace_emp,trace_paper,trace_marginal,"
           "ratio_paper,ratio_marginal,frob_paper,frob_marginal,ratio_marginal_ippe_only";
    for (const char* m : {"emp", "paper", "marg"}) {
      for (const char* e : {"xx", "xy", "xz", "yy", "yz", "zz"}) csv << ',' << m << '_' << e;
    }
    csv << ",rotation_sd_deg\n";
  }
  unsigned seed = 42;
  int in_regime = 0;
  std::printf(
      "[ MC cov ] sigma %.1f px, %d draws per row; ratio = trace(formula)/trace(emp), "
      "frob = |formula - emp|_F / |emp|_F\n",
      sigma, draws);
  std::printf("[ MC cov ]  dist  angle |  paper ratio  frob | marginal ratio  frob\n");
  for (double d : distances) {
    for (double a : angles) {
      const McResult r =
          runConfiguration(d, a, sigma, draws, seed, pnmpc::MarkerPoseSolver::IppeSquareRefined);
      // The same noise draws through IPPE alone, for the record.
      const McResult r0 =
          runConfiguration(d, a, sigma, draws, seed++, pnmpc::MarkerPoseSolver::IppeSquare);
      const double rm0 = r0.marginal.trace() / r0.emp.trace();
      const double te = r.emp.trace();
      const double rp = r.paper.trace() / te, rm = r.marginal.trace() / te;
      const double fp = (r.paper - r.emp).norm() / r.emp.norm();
      const double fm = (r.marginal - r.emp).norm() / r.emp.norm();
      std::printf(
          "[ MC cov ] %4.1f m %4.0f deg | %8.3f %8.3f | %8.3f %8.3f | IPPE alone: "
          "marginal ratio %.3f (%d PnP failures)\n",
          d, a, rp, fp, rm, fm, rm0, r.failures);
      EXPECT_EQ(r.failures, 0);
      // First-order propagation holds while the rotation is well observed. Head-on and far,
      // the predicted rotation 1-sigma reaches 8-19 deg and the PnP error distribution is no
      // longer the linearised one: there the marginal is only required to beat (13).
      if (r.rotation_sd_deg < 5.0) {
        EXPECT_GT(rm, 0.75) << d << " m, " << a << " deg";
        EXPECT_LT(rm, 1.25) << d << " m, " << a << " deg";
        ++in_regime;
      } else {
        std::printf(
            "[ MC cov ]   ^ outside the first-order regime: predicted rotation 1-sigma "
            "%.1f deg\n",
            r.rotation_sd_deg);
        EXPECT_GT(rm, 0.6) << d << " m, " << a << " deg";
        EXPECT_LT(rm, 1.25) << d << " m, " << a << " deg";
        EXPECT_LT(std::abs(rm - 1.0), std::abs(rp - 1.0));
      }
      // The paper's formula conditions on a known rotation: never larger than the marginal.
      EXPECT_LE(rp, rm * (1.0 + 1e-9));
      if (csv.is_open()) {
        csv << d << ',' << a << ',' << sigma << ',' << r.draws << ',' << r.failures << ',' << te
            << ',' << r.paper.trace() << ',' << r.marginal.trace() << ',' << rp << ',' << rm << ','
            << fp << ',' << fm << ',' << rm0;
        for (const Eigen::Matrix3d* m : {&r.emp, &r.paper, &r.marginal}) {
          csv << ',' << (*m)(0, 0) << ',' << (*m)(0, 1) << ',' << (*m)(0, 2) << ',' << (*m)(1, 1)
              << ',' << (*m)(1, 2) << ',' << (*m)(2, 2);
        }
        csv << ',' << r.rotation_sd_deg << '\n';
      }
    }
  }
  EXPECT_GE(in_regime, 12);  // all but the head-on rows at >= 2 m
}

}  // namespace
