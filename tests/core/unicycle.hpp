// A small non-aerial test problem for the generic core: a unicycle whose heading lives on the
// circle (stored as the unit vector (c, s), tangent dtheta), tracking a point past a circular
// obstacle, with a speed limit and bounded inputs. No aircraft header is included.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>

#include "pnmpc/core/ocp.hpp"

namespace pnmpc::test {

struct Unicycle {
  static constexpr int kNx = 5, kNdx = 4, kNu = 2;  // x = [px py c s v], u = [a omega]
  using State = Eigen::Matrix<double, kNx, 1>;
  using Tangent = Eigen::Matrix<double, kNdx, 1>;
  using Input = Eigen::Matrix<double, kNu, 1>;
  using Sensitivity = Eigen::Matrix<double, kNx, kNdx + kNu>;

  static State makeState(double px, double py, double theta, double v) {
    State x;
    x << px, py, std::cos(theta), std::sin(theta), v;
    return x;
  }
  void dynamics(const State& x, const Input& u, State& xd) const noexcept {
    xd << x(4) * x(2), x(4) * x(3), -x(3) * u(1), x(2) * u(1), u(0);
  }
  void sensitivityRate(const State& x, const Input& u, const Sensitivity& S, State& xd,
                       Sensitivity& K) const noexcept {
    dynamics(x, u, xd);
    Eigen::Matrix<double, kNx, kNx> F = Eigen::Matrix<double, kNx, kNx>::Zero();
    F(0, 2) = x(4);
    F(0, 4) = x(2);
    F(1, 3) = x(4);
    F(1, 4) = x(3);
    F(2, 3) = -u(1);
    F(3, 2) = u(1);
    K.noalias() = F * S;
    K(2, kNdx + 1) += -x(3);
    K(3, kNdx + 1) += x(2);
    K(4, kNdx + 0) += 1.0;
  }
  void tangentToEmbedding(const State& x, Eigen::Matrix<double, kNx, kNdx>& E) const noexcept {
    E.setZero();
    E(0, 0) = 1.0;
    E(1, 1) = 1.0;
    E(2, 2) = -x(3);
    E(3, 2) = x(2);
    E(4, 3) = 1.0;
  }
  template <int Options>
  void projectToTangent(const State& x, const Sensitivity& S,
                        Eigen::Matrix<double, kNdx, kNdx + kNu, Options>& AB) const noexcept {
    const double n2 = x(2) * x(2) + x(3) * x(3);
    AB.row(0) = S.row(0);
    AB.row(1) = S.row(1);
    AB.row(2) = (-x(3) / n2) * S.row(2) + (x(2) / n2) * S.row(3);
    AB.row(3) = S.row(4);
  }
  void normalize(State& x) const noexcept { x.segment<2>(2).normalize(); }
  static void retract(const State& x, const Tangent& d, State& out) noexcept {
    out = x;
    out(0) += d(0);
    out(1) += d(1);
    const double cd = std::cos(d(2)), sd = std::sin(d(2));
    out(2) = x(2) * cd - x(3) * sd;
    out(3) = x(3) * cd + x(2) * sd;
    out(4) += d(3);
  }
  static void difference(const State& x1, const State& x0, Tangent& d) noexcept {
    d(0) = x1(0) - x0(0);
    d(1) = x1(1) - x0(1);
    d(2) = std::atan2(x1(3) * x0(2) - x1(2) * x0(3), x1(2) * x0(2) + x1(3) * x0(3));
    d(3) = x1(4) - x0(4);
  }
};

/// Parameters per node: [px_ref py_ref c_ref s_ref v_ref obstacle_x obstacle_y radius].
template <int Horizon>
class UnicycleProblem {
 public:
  using Model = Unicycle;
  static constexpr int kHorizon = Horizon;
  static constexpr int kNr = 7, kNrN = 5, kNc = 2, kNcN = 1, kNp = 8;
  using D = OcpDims<UnicycleProblem>;
  template <int R>
  using Vec = Eigen::Matrix<double, R, 1>;
  template <int R, int C>
  using Mat = Eigen::Matrix<double, R, C>;
  using State = Unicycle::State;
  using Input = Unicycle::Input;
  using Param = Vec<kNp>;
  static constexpr int kNdx = 4, kNu = 2;
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  explicit UnicycleProblem(double dt = 0.1, int substeps = 2) : dt_(dt), substeps_(substeps) {}

  static Param param(double prx, double pry, double theta_r, double vr, double ox, double oy,
                     double rad) {
    Param p;
    p << prx, pry, std::cos(theta_r), std::sin(theta_r), vr, ox, oy, rad;
    return p;
  }

  const Model& model() const noexcept { return model_; }
  double dt() const noexcept { return dt_; }
  int substeps() const noexcept { return substeps_; }

  void stageResidual(int, const State& x, const Input& u, const Param& p, Vec<kNr>& r,
                     Mat<kNr, kNdx>& Jx, Mat<kNr, kNu>& Ju) const noexcept {
    r << x(0) - p(0), x(1) - p(1), x(2) - p(2), x(3) - p(3), x(4) - p(4), u(0), u(1);
    Jx.setZero();
    Jx(0, 0) = 1.0;
    Jx(1, 1) = 1.0;
    Jx(2, 2) = -x(3);
    Jx(3, 2) = x(2);
    Jx(4, 3) = 1.0;
    Ju.setZero();
    Ju(5, 0) = 1.0;
    Ju(6, 1) = 1.0;
  }
  void terminalResidual(const State& x, const Param& p, Vec<kNrN>& r,
                        Mat<kNrN, kNdx>& Jx) const noexcept {
    r << x(0) - p(0), x(1) - p(1), x(2) - p(2), x(3) - p(3), x(4) - p(4);
    Jx.setZero();
    Jx(0, 0) = 1.0;
    Jx(1, 1) = 1.0;
    Jx(2, 2) = -x(3);
    Jx(3, 2) = x(2);
    Jx(4, 3) = 1.0;
  }
  void stageWeights(int, Vec<kNr>& w) const noexcept {
    w << w_pos, w_pos, w_other, w_other, w_other, w_input, w_input;
  }
  void terminalWeights(Vec<kNrN>& w) const noexcept {
    w << 5 * w_pos, 5 * w_pos, 5 * w_other, 5 * w_other, 5 * w_other;
  }

  // Row 0: (p - o)'(p - o) >= radius^2 (the obstacle); row 1: |v| <= v_max.
  void stageConstraints(int, const State& x, const Input&, const Param& p, Vec<kNc>& c,
                        Vec<kNc>& lo, Vec<kNc>& hi, Mat<kNc, kNdx>& Cx,
                        Mat<kNc, kNu>& Cu) const noexcept {
    const double ex = x(0) - p(5), ey = x(1) - p(6);
    c << ex * ex + ey * ey, x(4);
    lo << p(7) * p(7), -v_max;
    hi << kInf, v_max;
    Cx.setZero();
    Cx(0, 0) = 2.0 * ex;
    Cx(0, 1) = 2.0 * ey;
    Cx(1, 3) = 1.0;
    Cu.setZero();
  }
  void terminalConstraints(const State& x, const Param& p, Vec<kNcN>& c, Vec<kNcN>& lo,
                           Vec<kNcN>& hi, Mat<kNcN, kNdx>& Cx) const noexcept {
    const double ex = x(0) - p(5), ey = x(1) - p(6);
    c << ex * ex + ey * ey;
    lo << p(7) * p(7);
    hi << kInf;
    Cx.setZero();
    Cx(0, 0) = 2.0 * ex;
    Cx(0, 1) = 2.0 * ey;
  }
  void inputBounds(int, Input& lo, Input& hi) const noexcept {
    lo << -a_max, -omega_max;
    hi << a_max, omega_max;
  }
  bool stageRowSoftenable(int i) const noexcept { return soft_obstacle && i == 0; }
  bool terminalRowSoftenable(int) const noexcept { return soft_obstacle; }

  double v_max = 1.0, a_max = 1.0, omega_max = 1.0;
  double w_pos = 1.0, w_other = 1.0, w_input = 1.0;
  bool soft_obstacle = true;

 private:
  Unicycle model_;
  double dt_;
  int substeps_;
};

}  // namespace pnmpc::test
