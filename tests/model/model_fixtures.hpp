// Random states and inputs for the model tests (fixed seeds).
#pragma once

#include <random>

#include "pnmpc/model/presets.hpp"

namespace pnmpc::test {

template <int N>
typename Gtmr<N>::State randomState(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  typename Gtmr<N>::State x;
  for (int i = 0; i < x.size(); ++i) x(i) = u(rng);
  x.template segment<4>(Gtmr<N>::kQ).normalize();
  x.template segment<3>(Gtmr<N>::kW) *= 3.0;  // up to 3 rad/s per axis
  for (int i = 0; i < N; ++i) x(Gtmr<N>::kG + i) = 3.0 + 2.0 * u(rng);
  return x;
}

template <int N>
typename Gtmr<N>::Input randomInput(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  typename Gtmr<N>::Input in;
  for (int i = 0; i < N; ++i) in(i) = u(rng);
  return in;
}

/// p with a full inertia (its diagonal kept, products of inertia added; still positive
/// definite): the dynamics' Jacobians are written entry by entry and must hold for all of J.
inline GtmrParameters withFullInertia(GtmrParameters p) {
  Eigen::Matrix3d c;
  c << 0.0, 0.07, -0.13, 0.07, 0.0, 0.05, -0.13, 0.05, 0.0;
  const Eigen::Vector3d s = p.inertia.diagonal().cwiseSqrt();
  p.inertia += c.cwiseProduct(s * s.transpose());
  return p;
}

/// max |a - b| / max(1, max |b|)
template <class A, class B>
double relativeError(const A& a, const B& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

}  // namespace pnmpc::test
