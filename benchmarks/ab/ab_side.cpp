// One side of the controller A/B harness: one configuration (PNMPC_AB_CONFIG: quad1_20,
// quad2_20, hexa3_20 or seed) of the library found first on the include path, with `pnmpc`
// renamed to PNMPC_AB_NAMESPACE so that two source trees link into one binary. The loop
// fixtures (benchmarks/control/bench_loop.hpp, tests/control/control_fixtures.hpp) are the
// current tree's for both sides. The factory is named PNMPC_AB_FACTORY (scripts/ab.sh).
#include <chrono>
#include <cstring>
#include <vector>

#include "ab_loop.hpp"

#define pnmpc PNMPC_AB_NAMESPACE
#include "control/bench_loop.hpp"
#undef pnmpc

namespace {

namespace lib = PNMPC_AB_NAMESPACE;

template <class C>
class Loop final : public AbLoop {
 public:
  using State = typename C::State;
  using Input = typename C::Input;

  Loop(const typename C::Config& cfg, std::vector<Eigen::Vector3d> markers,
       const lib::ReferencePoint& a, const lib::ReferencePoint& b, long period)
      : ctrl_(cfg),
        plant_(ctrl_.model(), 0.002, 1),
        markers_(std::move(markers)),
        a_(a),
        b_(b),
        period_(period) {}

  int stateSize() const override { return C::Model::kNx; }
  int inputSize() const override { return C::Model::kNu; }
  void start(double* x) override {
    Eigen::Map<State> out(x);
    out = lib::bench::startInHover(ctrl_, markers_);
  }
  double step(long k, const double* x, double* u) override {
    const lib::ReferencePoint& ref = (k / period_) % 2 == 0 ? a_ : b_;
    for (int i = 0; i <= C::kHorizon; ++i) ctrl_.setReference(i, ref);
    const State xs = Eigen::Map<const State>(x);
    const auto t0 = std::chrono::steady_clock::now();
    ctrl_.prepare();
    ctrl_.feedback(xs);
    const auto t1 = std::chrono::steady_clock::now();
    Eigen::Map<Input> out(u);
    out = ctrl_.command();
    return std::chrono::duration<double, std::micro>(t1 - t0).count();
  }
  void plant(const double* x, const double* u, double* x_next) const override {
    State xn;
    plant_.integrate(Eigen::Map<const State>(x), Eigen::Map<const Input>(u), xn);
    Eigen::Map<State> out(x_next);
    out = xn;
  }
  int qpIterations() const override { return ctrl_.info().qp_iterations; }

 private:
  C ctrl_;
  lib::Rk4<typename C::Model> plant_;
  std::vector<Eigen::Vector3d> markers_;
  lib::ReferencePoint a_, b_;
  long period_;
};

}  // namespace

AbLoop* PNMPC_AB_FACTORY() {
  using namespace lib;
  using namespace lib::bench;
#if defined(PNMPC_AB_CONFIG_quad1_20)
  return new Loop<PerceptiveController<4, 1, 20>>(
      quadConfig<1, 20>(), quadMarkers(), hoverAt(2.0, 0.0, 1.0), hoverAt(0.0, 0.0, 1.0), 1500);
#elif defined(PNMPC_AB_CONFIG_quad2_20)
  return new Loop<PerceptiveController<4, 2, 20>>(
      quadConfig<2, 20>(), quadMarkers(), hoverAt(2.0, 0.0, 1.0), hoverAt(0.0, 0.0, 1.0), 1500);
#elif defined(PNMPC_AB_CONFIG_hexa3_20)
  return new Loop<PerceptiveController<6, 3, 20>>(
      hexaConfig<20>(), hexaMarkers(), hoverAt(0.3, 0.0, 1.0, 0.35), hoverAt(0.0, 0.0, 1.0), 1500);
#elif defined(PNMPC_AB_CONFIG_seed)
  return new Loop<PerceptiveController<4, 0, 10, true>>(seedConfig(), {}, hoverAt(1.0, 0.0, 1.0),
                                                        hoverAt(0.0, 0.0, 1.0), 1500);
#else
#error "define one of PNMPC_AB_CONFIG_quad1_20, _quad2_20, _hexa3_20, _seed"
#endif
}
