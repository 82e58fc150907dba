#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include "control/control_fixtures.hpp"
#include "pnmpc/core/condensing.hpp"

namespace pnmpc {
namespace {

template <class A, class B>
double relErr(const A& a, const B& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

// A random state near hover with features placed in front of their cameras.
template <class Ocp>
void randomPoint(std::mt19937& rng, const Ocp& ocp, typename Ocp::State& x, typename Ocp::Input& u,
                 typename Ocp::Param& p) {
  using M = typename Ocp::Model;
  constexpr int n = M::kNumRotors;
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  x.template segment<3>(M::kP) = Eigen::Vector3d(U(rng), U(rng), 1.0 + 0.5 * U(rng));
  x.template segment<4>(M::kQ) = quatExp(0.3 * Eigen::Vector3d(U(rng), U(rng), 3.0 * U(rng)));
  x.template segment<3>(M::kV) = Eigen::Vector3d(U(rng), U(rng), U(rng));
  x.template segment<3>(M::kW) = Eigen::Vector3d(U(rng), U(rng), U(rng));
  for (int i = 0; i < n; ++i) x(M::kG + i) = 3.0 + U(rng);
  for (int i = 0; i < n; ++i) u(i) = 10.0 * U(rng);
  p.setZero();
  p.template segment<3>(Ocp::kPp) = Eigen::Vector3d(U(rng), U(rng), 1.0);
  p.template segment<4>(Ocp::kPq) = quatExp(0.2 * Eigen::Vector3d(U(rng), U(rng), U(rng)));
  for (int k : {Ocp::kPv, Ocp::kPw, Ocp::kPa, Ocp::kPwd})
    p.template segment<3>(k) = 0.5 * Eigen::Vector3d(U(rng), U(rng), U(rng));
  const Eigen::Matrix3d R = quatToRotation(x.template segment<4>(M::kQ));
  for (int j = 0; j < Ocp::kNumPairs; ++j) {
    const CameraExtrinsics& e = ocp.pairExtrinsics(j);
    const Eigen::Vector3d s(0.3 * U(rng), 0.3 * U(rng), 2.0 + U(rng));  // in the camera frame
    p.template segment<3>(Ocp::kPfeat + 6 * j) =
        x.template segment<3>(M::kP) + R * (e.R_BC * s + e.p_BC);
    p.template segment<3>(Ocp::kPfeat + 6 * j + 3) = 0.3 * Eigen::Vector3d(U(rng), U(rng), 0.0);
  }
}

template <class Ocp>
void checkJacobians(const Ocp& ocp, unsigned seed) {
  using M = typename Ocp::Model;
  constexpr int kNdx = Ocp::kNdx, kNu = Ocp::kNu, kNr = Ocp::kNr, kNc = Ocp::kNc;
  constexpr int kNrN = Ocp::kNrN, kNcN = Ocp::kNcN;
  std::mt19937 rng(seed);
  const double h = 1e-6;
  for (int trial = 0; trial < 30; ++trial) {
    typename Ocp::State x;
    typename Ocp::Input u;
    typename Ocp::Param p;
    randomPoint(rng, ocp, x, u, p);
    Eigen::Matrix<double, kNr, 1> r, rp, rm;
    Eigen::Matrix<double, kNr, kNdx> Jx, Jx_fd, dummy_x;
    Eigen::Matrix<double, kNr, kNu> Ju, Ju_fd, dummy_u;
    ocp.stageResidual(0, x, u, p, r, Jx, Ju);
    Eigen::Matrix<double, kNc, 1> c, cp, cm, lo, hi;
    Eigen::Matrix<double, kNc, kNdx> Cx, Cx_fd, cdx;
    Eigen::Matrix<double, kNc, kNu> Cu, Cu_fd, cdu;
    ocp.stageConstraints(0, x, u, p, c, lo, hi, Cx, Cu);
    Eigen::Matrix<double, kNrN, 1> rN, rNp, rNm;
    Eigen::Matrix<double, kNrN, kNdx> JN, JN_fd, dN;
    ocp.terminalResidual(x, p, rN, JN);
    Eigen::Matrix<double, kNcN, 1> cN, cNp, cNm, loN, hiN;
    Eigen::Matrix<double, kNcN, kNdx> CN, CN_fd, dCN;
    ocp.terminalConstraints(x, p, cN, loN, hiN, CN);
    for (int j = 0; j < kNdx; ++j) {
      typename M::Tangent d = M::Tangent::Zero();
      d(j) = h;
      typename Ocp::State xp, xm;
      M::retract(x, d, xp);
      M::retract(x, -d, xm);
      ocp.stageResidual(0, xp, u, p, rp, dummy_x, dummy_u);
      ocp.stageResidual(0, xm, u, p, rm, dummy_x, dummy_u);
      Jx_fd.col(j) = (rp - rm) / (2 * h);
      ocp.stageConstraints(0, xp, u, p, cp, lo, hi, cdx, cdu);
      ocp.stageConstraints(0, xm, u, p, cm, lo, hi, cdx, cdu);
      Cx_fd.col(j) = (cp - cm) / (2 * h);
      ocp.terminalResidual(xp, p, rNp, dN);
      ocp.terminalResidual(xm, p, rNm, dN);
      JN_fd.col(j) = (rNp - rNm) / (2 * h);
      ocp.terminalConstraints(xp, p, cNp, loN, hiN, dCN);
      ocp.terminalConstraints(xm, p, cNm, loN, hiN, dCN);
      CN_fd.col(j) = (cNp - cNm) / (2 * h);
    }
    for (int j = 0; j < kNu; ++j) {
      typename Ocp::Input up = u, um = u;
      up(j) += h;
      um(j) -= h;
      ocp.stageResidual(0, x, up, p, rp, dummy_x, dummy_u);
      ocp.stageResidual(0, x, um, p, rm, dummy_x, dummy_u);
      Ju_fd.col(j) = (rp - rm) / (2 * h);
      ocp.stageConstraints(0, x, up, p, cp, lo, hi, cdx, cdu);
      ocp.stageConstraints(0, x, um, p, cm, lo, hi, cdx, cdu);
      Cu_fd.col(j) = (cp - cm) / (2 * h);
    }
    // The declared unit rows (stageUnitRows, terminalUnitRows) are unit rows here.
    int unit[kNr], unit_n[kNrN];
    ocp.stageUnitRows(unit);
    ocp.terminalUnitRows(unit_n);
    Eigen::Matrix<double, kNr, kNdx + kNu> J;
    J << Jx, Ju;
    int declared = 0;
    for (int i = 0; i < kNr; ++i) {
      if (unit[i] < 0) continue;
      ++declared;
      Eigen::Matrix<double, 1, kNdx + kNu> e = Eigen::Matrix<double, 1, kNdx + kNu>::Zero();
      e(unit[i]) = 1.0;
      EXPECT_EQ(J.row(i), e) << "stage row " << i << " is declared a unit row";
    }
    EXPECT_EQ(declared, 9 + kNu);
    // The row-major forms (which the condensing uses) hold the same values, bit for bit, and
    // residuals: the same code writes them.
    Eigen::Matrix<double, kNr, kNdx + kNu, Eigen::RowMajor> Jrow =
        Eigen::Matrix<double, kNr, kNdx + kNu, Eigen::RowMajor>::Constant(7.0);
    Eigen::Matrix<double, kNr, 1> r_row;
    ocp.stageResidual(0, x, u, p, r_row, Jrow);
    EXPECT_TRUE((Jrow.array() == J.array()).all()) << "row-major stage Jacobian, trial " << trial;
    EXPECT_TRUE((r_row.array() == r.array()).all()) << "row-major stage residual, trial " << trial;
    Eigen::Matrix<double, kNrN, kNdx, Eigen::RowMajor> JNrow =
        Eigen::Matrix<double, kNrN, kNdx, Eigen::RowMajor>::Constant(7.0);
    Eigen::Matrix<double, kNrN, 1> rN_row;
    ocp.terminalResidual(x, p, rN_row, JNrow);
    EXPECT_TRUE((JNrow.array() == JN.array()).all()) << "row-major terminal Jacobian, " << trial;
    EXPECT_TRUE((rN_row.array() == rN.array()).all()) << "row-major terminal residual, " << trial;
    for (int i = 0; i < kNrN; ++i) {
      if (unit_n[i] < 0) continue;
      Eigen::Matrix<double, 1, kNdx> e = Eigen::Matrix<double, 1, kNdx>::Zero();
      e(unit_n[i]) = 1.0;
      EXPECT_EQ(JN.row(i), e) << "terminal row " << i << " is declared a unit row";
    }
    EXPECT_LT(relErr(Jx, Jx_fd), 1e-6) << "stage residual, trial " << trial;
    EXPECT_LT(relErr(Ju, Ju_fd), 1e-6) << "stage residual, trial " << trial;
    EXPECT_LT(relErr(Cx, Cx_fd), 1e-6) << "stage rows, trial " << trial;
    EXPECT_LT(relErr(Cu, Cu_fd), 1e-6) << "stage rows, trial " << trial;
    EXPECT_LT(relErr(JN, JN_fd), 1e-6) << "terminal residual, trial " << trial;
    EXPECT_LT(relErr(CN, CN_fd), 1e-6) << "terminal rows, trial " << trial;
  }
}

// The condensing takes the GTMR's residual Jacobians row-major (checked against the column-major
// ones in checkJacobians); a problem without those members keeps the column-major path.
static_assert(Condensing<GtmrOcp<4, 2, 20>>::kRowMajorResidual &&
                  Condensing<GtmrOcp<4, 0, 10, true>>::kRowMajorResidual &&
                  Condensing<GtmrOcp<6, 3, 20>>::kRowMajorResidual,
              "GtmrOcp has the row-major residual members");

TEST(GtmrOcp, QuadTwoPairsJacobiansMatchCentralDifferences) {
  const Gtmr<4> quad(presets::quadrotorX());
  const GtmrOcp<4, 2, 20> ocp(quad, 0.05, 1, GtmrWeights{},
                              {test::frontCamera(), test::downCamera()}, {{0}, {1}});
  checkJacobians(ocp, 21);
}

TEST(GtmrOcp, QuadMotorLimitedRatesJacobiansMatchCentralDifferences) {
  const Gtmr<4> quad(presets::quadrotorXMotorLimited());
  const GtmrOcp<4, 1, 10, true> ocp(quad, 0.1, 1, GtmrWeights{}, {test::downCamera()}, {{0}});
  checkJacobians(ocp, 22);
}

TEST(GtmrOcp, HexaThreePairsJacobiansMatchCentralDifferences) {
  const Gtmr<6> hexa(presets::tiltedHexarotor());
  const GtmrOcp<6, 3, 20> ocp(hexa, 0.05, 1, GtmrWeights{},
                              {test::frontCamera(), test::downCamera()}, {{0}, {1}, {1}});
  checkJacobians(ocp, 23);
}

// A Condensing of the problem linearised on a random trajectory near hover, with gaps, and
// condensed; null when either step fails.
template <class Ocp>
std::unique_ptr<Condensing<Ocp>> condensedAtRandom(const Ocp& ocp, unsigned seed,
                                                   double regularisation) {
  constexpr int N = Ocp::kHorizon;
  std::mt19937 rng(seed);
  std::vector<typename Ocp::State> xs(N + 1);
  std::vector<typename Ocp::Input> us(N);
  std::vector<typename Ocp::Param> ps(N + 1);
  for (int k = 0; k <= N; ++k) {
    typename Ocp::Input u;
    randomPoint(rng, ocp, xs[k], u, ps[k]);
    if (k < N) us[k] = u;
  }
  const Rk4<typename Ocp::Model> rk4(ocp.model(), ocp.dt(), ocp.substeps());
  auto cond = std::make_unique<Condensing<Ocp>>();
  if (!std::isfinite(cond->linearize(ocp, rk4, xs, us, ps, regularisation)) || !cond->condense())
    return nullptr;
  return cond;
}

// The condensed rows of the GTMR problems against the dense products of the stage blocks:
// row i of node k is Cx_k G_kj over the inputs of node j < k (G_kj = A_k-1 .. A_j+1 B_j) and
// Cu_k at node k, scaled by row_scale (dropped rows zero). The motor-limited quad's
// gamma-dependent rate rows have one entry each (the condensing's scaled copies), its thrust
// rows are unit rows (copies), the FoV rows dense: every kind of row the forward sweep takes
// apart. A random trajectory near hover, with gaps. Each row is zero beyond row_length (0 for a
// dropped row, and only then); `shorter` counts the rows whose length is below their reach
// (the FoV rows, which have no inputs of their own node).
template <class Ocp>
double condensedRowsWorst(const Ocp& ocp, unsigned seed, int& shorter) {
  constexpr int N = Ocp::kHorizon, nu = Ocp::kNu, ndx = Ocp::kNdx, nc = Ocp::kNc;
  const auto cond = condensedAtRandom(ocp, seed, 0.0);
  if (!cond) return std::numeric_limits<double>::infinity();
  double worst = 0.0;
  for (int k = 0; k <= N; ++k) {
    // G = [G_k0 .. G_k,k-1] (ndx x k nu), by the recursion G_k+1 = [A_k G_k, B_k].
    Eigen::MatrixXd G = Eigen::MatrixXd::Zero(ndx, 0);
    for (int l = 0; l < k; ++l) {
      const auto& AB = cond->node(l).AB;
      Eigen::MatrixXd next(ndx, (l + 1) * nu);
      next.leftCols(l * nu) = AB.leftCols(ndx) * G;
      next.rightCols(nu) = AB.rightCols(nu);
      G = next;
    }
    const int rows = k < N ? nc : Ocp::kNcN;
    for (int i = 0; i < rows; ++i) {
      const int g = k * nc + i;
      Eigen::RowVectorXd want = Eigen::RowVectorXd::Zero(N * nu);
      if (k < N) {
        want.head(k * nu) = cond->node(k).Cx.row(i) * G;
        want.segment(k * nu, nu) = cond->node(k).Cu.row(i);
      } else {
        want = cond->terminalCx().row(i) * G;
      }
      want *= cond->row_scale(g);
      worst = std::max(worst, (cond->A.row(g) - want).cwiseAbs().maxCoeff());
      const int len = cond->row_length(g), reach = k < N ? (k + 1) * nu : N * nu;
      const bool zero_beyond = len >= 0 && len <= reach &&
                               (len == N * nu || cond->A.row(g).tail(N * nu - len).isZero(0));
      if (!zero_beyond || (len == 0) != (cond->row_dropped(g) == 1))
        worst = std::numeric_limits<double>::infinity();
      shorter += len < reach ? 1 : 0;
    }
  }
  return worst;
}

TEST(GtmrOcp, CondensedRowsEqualTheDenseProducts) {
  const Gtmr<4> motor_quad(presets::quadrotorXMotorLimited());
  const GtmrOcp<4, 1, 10, true> seed_like(motor_quad, 0.1, 1, GtmrWeights{}, {test::downCamera()},
                                          {{0}});
  const Gtmr<4> quad(presets::quadrotorX());
  const GtmrOcp<4, 2, 20> two_pairs(quad, 0.05, 1, GtmrWeights{},
                                    {test::frontCamera(), test::downCamera()}, {{0}, {1}});
  double worst = 0.0;
  int shorter = 0;
  for (unsigned seed = 1; seed <= 3; ++seed) {
    worst = std::max(worst, condensedRowsWorst(seed_like, seed, shorter));
    worst = std::max(worst, condensedRowsWorst(two_pairs, seed, shorter));
  }
  EXPECT_LT(worst, 1e-12);
  EXPECT_GT(shorter, 0) << "the FoV rows end a block before their reach";
  std::printf("condensed rows against the dense products: worst difference %.1e\n", worst);
}

// The backward products over the GTMR's thrust rows (Gtmr::kIntegratedInputs: the condensing's
// GEMMs skip them and add their two entries per row by hand) against Eigen's dense products of
// the stored [A B]: condense()'s K_k = Z_k + [A B]'W_k+1 [A B] (all of it) and riccati()'s
// blocks Qh, St, Rh with P_k = Qh - St Rh^-1 St' and F_k' = -St Rh^-1. A random trajectory near
// hover, with gaps.
template <class Ocp>
double costToGoWorst(const Ocp& ocp, unsigned seed) {
  constexpr int N = Ocp::kHorizon, nu = Ocp::kNu, ndx = Ocp::kNdx;
  static_assert(Ocp::Model::kIntegratedInputs == nu, "the GTMR's thrusts integrate the inputs");
  const auto cond = condensedAtRandom(ocp, seed, 1e-6);
  if (!cond) return std::numeric_limits<double>::infinity();
  double worst = 0.0;
  Eigen::MatrixXd next = cond->node(N).K.topLeftCorner(ndx, ndx);
  for (int k = N - 1; k >= 0; --k) {
    const auto& n = cond->node(k);
    const Eigen::MatrixXd AB = n.AB;
    const Eigen::MatrixXd want = n.Z + AB.transpose() * next * AB;
    worst = std::max(worst, relErr(n.K, want));
    next = n.K.topLeftCorner(ndx, ndx);
  }
  if (!cond->riccati()) return std::numeric_limits<double>::infinity();
  next = cond->node(N).K.topLeftCorner(ndx, ndx);
  for (int k = N - 1; k >= 0; --k) {
    const auto& n = cond->node(k);
    const Eigen::MatrixXd AB = n.AB;
    const Eigen::MatrixXd Kd = n.Z + AB.transpose() * next * AB;
    const Eigen::MatrixXd St = Kd.topRightCorner(ndx, nu), Rh = Kd.bottomRightCorner(nu, nu);
    const Eigen::LLT<Eigen::MatrixXd> llt(Rh);
    const Eigen::MatrixXd P = Kd.topLeftCorner(ndx, ndx) - St * llt.solve(St.transpose());
    const Eigen::MatrixXd Ft = -llt.solve(St.transpose()).transpose();
    worst = std::max(worst, relErr(n.K.rightCols(nu), Kd.rightCols(nu)));
    worst = std::max(worst, relErr(n.K.topLeftCorner(ndx, ndx), P));
    worst = std::max(worst, relErr(n.Ft, Ft));
    next = n.K.topLeftCorner(ndx, ndx);
  }
  return worst;
}

TEST(GtmrOcp, CostToGoOverTheThrustRowsEqualsTheDenseProduct) {
  const Gtmr<4> motor_quad(presets::quadrotorXMotorLimited());
  const GtmrOcp<4, 0, 10, true> seed_like(motor_quad, 0.1, 1, GtmrWeights{}, {}, {});
  const Gtmr<4> quad(presets::quadrotorX());
  const GtmrOcp<4, 2, 20> two_pairs(quad, 0.05, 1, GtmrWeights{},
                                    {test::frontCamera(), test::downCamera()}, {{0}, {1}});
  const Gtmr<6> hexa(presets::tiltedHexarotor());
  const GtmrOcp<6, 3, 10> hexa_pairs(hexa, 0.1, 2, GtmrWeights{},
                                     {test::frontCamera(), test::downCamera()}, {{1}, {0}, {1}});
  double worst = 0.0;
  for (unsigned seed = 1; seed <= 3; ++seed) {
    worst = std::max(worst, costToGoWorst(seed_like, seed));
    worst = std::max(worst, costToGoWorst(two_pairs, seed));
    worst = std::max(worst, costToGoWorst(hexa_pairs, seed));
  }
  EXPECT_LT(worst, 1e-11);
  std::printf("cost-to-go products against Eigen's dense ones: worst relative difference %.1e\n",
              worst);
}

TEST(GtmrOcp, FovRowsAreFeasibleExactlyWhenTheFeatureIsVisible) {
  const Gtmr<4> quad(presets::quadrotorX());
  const GtmrOcp<4, 1, 10> ocp(quad, 0.1, 1, GtmrWeights{}, {test::frontCamera()}, {{0}});
  using Ocp = GtmrOcp<4, 1, 10>;
  std::mt19937 rng(24);
  std::uniform_real_distribution<double> U(-3.0, 3.0);
  Ocp::State x =
      Gtmr<4>::makeState(Eigen::Vector3d(0, 0, 1), quatIdentity(), Gtmr<4>::Thrusts::Constant(3.0));
  const Camera cam(test::frontCamera());
  for (int t = 0; t < 500; ++t) {
    Ocp::Param p = Ocp::Param::Zero();
    p.segment<4>(Ocp::kPq) = quatIdentity();
    p.segment<3>(Ocp::kPfeat) = Eigen::Vector3d(U(rng), U(rng), 1.0 + U(rng));
    Eigen::Matrix<double, Ocp::kNcN, 1> c, lo, hi;
    Eigen::Matrix<double, Ocp::kNcN, Ocp::kNdx> J;
    ocp.terminalConstraints(x, p, c, lo, hi, J);
    const Eigen::Vector3d s =
        featureInCamera(ocp.pairExtrinsics(0), x.segment<3>(0), Eigen::Matrix3d::Identity(),
                        p.segment<3>(Ocp::kPfeat));
    const bool rows_ok = (c.tail<4>().array() <= hi.tail<4>().array()).all();
    EXPECT_EQ(rows_ok, cam.fov().contains(s)) << s.transpose();
  }
}

TEST(GtmrOcp, BadConfigurationNamesTheField) {
  const Gtmr<4> quad(presets::quadrotorX());
  using Ocp = GtmrOcp<4, 2, 10>;
  auto message = [&](auto&& make) -> std::string {
    try {
      make();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message([&] {
              Ocp(quad, 0.1, 1, GtmrWeights{}, {test::frontCamera()}, {{0}});
            }).find("pairs"),
            std::string::npos);
  EXPECT_NE(message([&] {
              Ocp(quad, 0.1, 1, GtmrWeights{}, {test::frontCamera()}, {{0}, {3}});
            }).find("pairs[1].camera"),
            std::string::npos);
  GtmrWeights w;
  w.input = 0.0;
  EXPECT_NE(message([&] {
              Ocp(quad, 0.1, 1, w, {test::frontCamera()}, {{0}, {0}});
            }).find("weights.input"),
            std::string::npos);
  EXPECT_NE(message([&] {
              Ocp(quad, -0.1, 1, GtmrWeights{}, {test::frontCamera()}, {{0}, {0}});
            }).find("dt"),
            std::string::npos);
  CameraConfig bad = test::frontCamera();
  bad.intrinsics.fx = -1.0;
  EXPECT_NE(message([&] {
              Ocp(quad, 0.1, 1, GtmrWeights{}, {bad}, {{0}, {0}});
            }).find("fx"),
            std::string::npos);
  const Gtmr<4> motor_quad(presets::quadrotorXMotorLimited());
  EXPECT_NE(message([&] {
              Ocp(motor_quad, 0.1, 1, GtmrWeights{}, {test::frontCamera()}, {{0}, {0}});
            }).find("rate_kind"),
            std::string::npos);
}

}  // namespace
}  // namespace pnmpc
