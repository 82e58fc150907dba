// The controller A/B harness (scripts/ab.sh): side A (a given revision) and side B (the working
// tree) of each configuration in one binary, run on the same closed-loop states, alternating
// which side goes first, so that the host's drift (30 % within minutes on the shared machine)
// hits both alike. The plant follows side B's commands. Reports per side the median and p99 of
// the step (prepare + feedback), and the per-step ratio B / A (p10, median, p90), which is the
// figure to compare: both sides share the caches, so absolute times read higher than in the
// loop benchmarks.
//   ab_main [steps]     (PNMPC_AB_CONFIGS lists the configurations compiled in)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <vector>

#include "ab_loop.hpp"

#define X(c)          \
  AbLoop* ab_a_##c(); \
  AbLoop* ab_b_##c();
PNMPC_AB_CONFIGS
#undef X

namespace {

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[static_cast<std::size_t>(q * double(v.size() - 1))];
}

void run(const char* name, AbLoop* a_raw, AbLoop* b_raw, long steps) {
  const std::unique_ptr<AbLoop> a(a_raw), b(b_raw);
  const int nx = b->stateSize(), nu = b->inputSize();
  std::vector<double> x(nx), xa(nx), xn(nx), ua(nu), ub(nu);
  a->start(xa.data());
  b->start(x.data());
  std::vector<double> ta, tb, ratio;
  double du = 0.0;
  long ia = 0, ib = 0;
  const long warmup = 100;
  for (long k = 0; k < steps + warmup; ++k) {
    double t_a, t_b;
    if (k % 2 == 0) {
      t_a = a->step(k, x.data(), ua.data());
      t_b = b->step(k, x.data(), ub.data());
    } else {
      t_b = b->step(k, x.data(), ub.data());
      t_a = a->step(k, x.data(), ua.data());
    }
    if (k >= warmup) {
      ta.push_back(t_a);
      tb.push_back(t_b);
      ratio.push_back(t_b / t_a);
      ia += a->qpIterations();
      ib += b->qpIterations();
      for (int i = 0; i < nu; ++i) du = std::max(du, std::abs(ua[i] - ub[i]));
    }
    b->plant(x.data(), ub.data(), xn.data());
    x.swap(xn);
  }
  std::printf(
      "%-9s A p50 %7.1f p99 %7.1f | B p50 %7.1f p99 %7.1f us | B/A per step p10 %.3f p50 %.3f "
      "p90 %.3f | QP iterations A %ld B %ld | max |u_A - u_B| %.1e\n",
      name, quantile(ta, 0.5), quantile(ta, 0.99), quantile(tb, 0.5), quantile(tb, 0.99),
      quantile(ratio, 0.1), quantile(ratio, 0.5), quantile(ratio, 0.9), ia, ib, du);
}

}  // namespace

int main(int argc, char** argv) {
  const long steps = argc > 1 ? std::atol(argv[1]) : 3000;
#define X(c) run(#c, ab_a_##c(), ab_b_##c(), steps);
  PNMPC_AB_CONFIGS
#undef X
  return 0;
}
