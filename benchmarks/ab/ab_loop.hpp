// The interface between the A/B harness (ab_main.cpp) and its two sides (ab_side.cpp, compiled
// once against each source tree with every `pnmpc` renamed; see scripts/ab.sh). Plain types only:
// the two sides' pnmpc types are distinct and must not meet.
#pragma once

/// One controller configuration of one source tree, run on states given by the harness.
class AbLoop {
 public:
  virtual ~AbLoop() = default;
  virtual int stateSize() const = 0;
  virtual int inputSize() const = 0;
  /// Resets the controller at rest in hover (bench_loop.hpp's startInHover) and writes that state.
  virtual void start(double* x) = 0;
  /// Control step `k` at state x (the reference switches every `period` steps, as in the loop
  /// benchmarks): prepare() then feedback(x). Writes u_0 and returns the step's wall time [µs].
  virtual double step(long k, const double* x, double* u) = 0;
  /// x_next = the plant (RK4, 2 ms) from x under u.
  virtual void plant(const double* x, const double* u, double* x_next) const = 0;
  /// Working-set changes of the last step's QPs.
  virtual int qpIterations() const = 0;
};
