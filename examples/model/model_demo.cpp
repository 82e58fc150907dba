// Prints, for the quad and hexa presets, the allocation rank, the hover thrusts and, for the
// fully actuated hexarotor, the largest roll and pitch at which it can hover within its bounds.
#include <cstdio>

#include "pnmpc/model/gtmr.hpp"
#include "pnmpc/model/presets.hpp"

namespace {

constexpr double kPi = 3.14159265358979323846;

template <int N>
bool hoverWithinBounds(const pnmpc::Gtmr<N>& model, const pnmpc::Quat& q) {
  typename pnmpc::Gtmr<N>::Thrusts gamma;
  if (!model.hoverThrusts(q, gamma)) return false;
  const auto& l = model.parameters().limits;
  for (int i = 0; i < N; ++i)
    if (gamma(i) < l.gamma_min[i] || gamma(i) > l.gamma_max[i]) return false;
  return true;
}

// Largest tilt angle (degrees) about `axis` for which hovering stays within the thrust bounds,
// by bisection (hover feasibility shrinks monotonically with the tilt for these presets).
template <int N>
double largestHoverTilt(const pnmpc::Gtmr<N>& model, const Eigen::Vector3d& axis) {
  double lo = 0.0, hi = 90.0;
  if (!hoverWithinBounds(model, pnmpc::quatIdentity())) return -1.0;
  for (int it = 0; it < 50; ++it) {
    const double mid = 0.5 * (lo + hi);
    (hoverWithinBounds(model, pnmpc::quatExp(mid * kPi / 180.0 * axis)) ? lo : hi) = mid;
  }
  return lo;
}

template <int N>
void report(const char* name, const pnmpc::GtmrParameters& params) {
  const pnmpc::Gtmr<N> model(params);
  typename pnmpc::Gtmr<N>::Thrusts gamma;
  model.hoverThrusts(pnmpc::quatIdentity(), gamma);
  std::printf("%s: %d rotors, mass %.2f kg, allocation rank %d (%s)\n", name, N, model.mass(),
              model.allocationRank(),
              model.allocationRank() == 6 ? "fully actuated" : "under-actuated");
  std::printf("  hover thrusts [N]:");
  for (int i = 0; i < N; ++i) std::printf(" %.4f", gamma(i));
  std::printf("   (bounds %.2f..%.2f N)\n", params.limits.gamma_min[0], params.limits.gamma_max[0]);
  if (model.allocationRank() == 6) {
    std::printf(
        "  largest hover tilt within the thrust bounds: roll +%.1f / -%.1f deg, "
        "pitch +%.1f / -%.1f deg\n",
        largestHoverTilt(model, Eigen::Vector3d::UnitX()),
        largestHoverTilt(model, -Eigen::Vector3d::UnitX()),
        largestHoverTilt(model, Eigen::Vector3d::UnitY()),
        largestHoverTilt(model, -Eigen::Vector3d::UnitY()));
  } else {
    std::printf("  cannot hover tilted (thrust axes are collinear)\n");
  }
}

}  // namespace

int main() {
  report<4>("quadrotor X preset", pnmpc::presets::quadrotorX());
  report<6>("tilted hexarotor preset", pnmpc::presets::tiltedHexarotor());
  return 0;
}
