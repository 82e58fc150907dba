// prepare() and feedback() at the aerial sizes: the GTMR quadrotor model (nx = 17 stored, 16
// tangent, nu = 4) with a synthetic tracking problem of the controller's dimensions: residual
// [x ⊟ x_ref; 0.1 u] (20), 16 rows per node (4 thrust-bound rows and 12 linear rows in position
// and attitude with fixed random normals) and 16 terminal rows. Every iteration restarts from the
// same hover plan (reference 0.5 m away) with a fixed-seed 1 cm perturbation of the measured
// position, so it times the condensing at this size at one representative linearisation point;
// few rows are active there, so the QP part is optimistic. The real problem comes with the
// controller issue.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <limits>
#include <random>
#include <vector>

#include "pnmpc/core/rti.hpp"
#include "pnmpc/model/gtmr.hpp"
#include "pnmpc/model/presets.hpp"

namespace {

using Quad = pnmpc::Gtmr<4>;

template <int N>
class HoverProblem {
 public:
  using Model = Quad;
  static constexpr int kHorizon = N;
  static constexpr int kNr = 20, kNrN = 16, kNc = 16, kNcN = 16, kNp = 17;
  template <int R>
  using Vec = Eigen::Matrix<double, R, 1>;
  template <int R, int C>
  using Mat = Eigen::Matrix<double, R, C>;
  using State = Quad::State;
  using Input = Quad::Input;
  using Param = Vec<kNp>;
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  explicit HoverProblem(const Quad& quad) : quad_(&quad) {
    std::mt19937 rng(5);
    std::normal_distribution<double> n(0.0, 1.0);
    for (int i = 0; i < 12; ++i)
      for (int j = 0; j < 6; ++j) normals_(i, j) = n(rng);
  }
  const Model& model() const noexcept { return *quad_; }
  double dt() const noexcept { return 0.05; }
  int substeps() const noexcept { return 1; }

  void stageResidual(int, const State& x, const Input& u, const Param& p, Vec<kNr>& r,
                     Mat<kNr, 16>& Jx, Mat<kNr, 4>& Ju) const noexcept {
    Quad::Tangent d;
    Quad::difference(x, p, d);
    r << d, 0.1 * u;
    Jx.setZero();
    Jx.topRows<16>().setIdentity();
    Ju.setZero();
    Ju.bottomRows<4>().diagonal().setConstant(0.1);
  }
  void terminalResidual(const State& x, const Param& p, Vec<kNrN>& r,
                        Mat<kNrN, 16>& Jx) const noexcept {
    Quad::Tangent d;
    Quad::difference(x, p, d);
    r = d;
    Jx.setIdentity();
  }
  void stageWeights(int, Vec<kNr>& w) const noexcept {
    w.setOnes();
    w.head<3>().setConstant(10.0);
  }
  void terminalWeights(Vec<kNrN>& w) const noexcept { w.setConstant(10.0); }
  template <int R>
  void rows(const State& x, Vec<R>& c, Vec<R>& lo, Vec<R>& hi, Mat<R, 16>& Cx) const noexcept {
    Cx.setZero();
    for (int i = 0; i < 4; ++i) {
      c(i) = x(Quad::kG + i);
      lo(i) = 0.0;
      hi(i) = 8.0;
      Cx(i, Quad::kDg + i) = 1.0;
    }
    Eigen::Matrix<double, 6, 1> z;
    z << x.segment<3>(Quad::kP), pnmpc::quatLog(x.segment<4>(Quad::kQ));
    for (int i = 0; i < 12; ++i) {
      c(4 + i) = normals_.row(i).dot(z);
      lo(4 + i) = -kInf;
      hi(4 + i) = 1.5;
      Cx.template block<1, 6>(4 + i, 0) = normals_.row(i);
    }
  }
  void stageConstraints(int, const State& x, const Input&, const Param&, Vec<kNc>& c, Vec<kNc>& lo,
                        Vec<kNc>& hi, Mat<kNc, 16>& Cx, Mat<kNc, 4>& Cu) const noexcept {
    rows(x, c, lo, hi, Cx);
    Cu.setZero();
  }
  void terminalConstraints(const State& x, const Param&, Vec<kNcN>& c, Vec<kNcN>& lo, Vec<kNcN>& hi,
                           Mat<kNcN, 16>& Cx) const noexcept {
    rows(x, c, lo, hi, Cx);
  }
  void inputBounds(int, Input& lo, Input& hi) const noexcept {
    lo.setConstant(-40.0);
    hi.setConstant(40.0);
  }
  bool stageRowSoftenable(int i) const noexcept { return i >= 4; }
  bool terminalRowSoftenable(int i) const noexcept { return i >= 4; }

 private:
  const Quad* quad_;
  Eigen::Matrix<double, 12, 6> normals_;
};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

template <int N>
void BM_AerialSizedRti(benchmark::State& state) {
  const Quad quad(pnmpc::presets::quadrotorX());
  const HoverProblem<N> prob(quad);
  pnmpc::RtiSolver<HoverProblem<N>> rti(prob);
  const pnmpc::GtmrParameters params = pnmpc::presets::quadrotorX();
  const Quad::Thrusts g = Quad::Thrusts::Constant(params.mass * params.gravity / 4.0);
  const Quad::State hover = Quad::makeState(Eigen::Vector3d::Zero(), pnmpc::quatIdentity(), g);
  Quad::State ref = hover;
  ref(0) = 0.5;
  ref(2) = 0.3;
  for (int k = 0; k <= N; ++k) rti.setParameter(k, ref);
  rti.initialize(hover, Quad::Input::Zero());
  const std::vector<Quad::State> xs0 = rti.states();
  const std::vector<Quad::Input> us0 = rti.inputs();
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<double> tp, tf, it, tq;
  tp.reserve(1 << 20);
  tf.reserve(1 << 20);
  it.reserve(1 << 20);
  int bad = 0;
  for (auto _ : state) {
    state.PauseTiming();
    rti.setTrajectory(xs0, us0);
    Quad::State x = hover;
    for (int i = 0; i < 3; ++i) x(i) += noise(rng);
    state.ResumeTiming();
    rti.prepare();
    Quad::Input u;
    const pnmpc::Status st = rti.feedback(x, u);
    benchmark::DoNotOptimize(u);
    state.PauseTiming();
    bad += st != pnmpc::Status::Solved;
    tp.push_back(rti.info().prepare_time_us);
    tf.push_back(rti.info().feedback_time_us);
    tq.push_back(rti.info().prepare_qp_time_us);
    it.push_back(rti.info().qp_iterations + rti.info().prepare_qp_iterations);
    state.ResumeTiming();
  }
  state.counters["prepare_p50_us"] = quantile(tp, 0.5);
  state.counters["feedback_p50_us"] = quantile(tf, 0.5);
  state.counters["prepare_qp_p50_us"] = quantile(tq, 0.5);
  state.counters["qp_iter_p50"] = quantile(it, 0.5);
  state.counters["not_solved"] = bad;
}

BENCHMARK_TEMPLATE(BM_AerialSizedRti, 10)->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_AerialSizedRti, 20)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
