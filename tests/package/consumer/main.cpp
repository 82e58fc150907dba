// A flight-stack-like consumer: includes the umbrella header of an installed pnmpc.
#include <pnmpc/pnmpc.hpp>

int main() {
  const pnmpc::Gtmr<4> quad(pnmpc::presets::quadrotorX());
  pnmpc::Gtmr<4>::Thrusts gamma;
  return quad.hoverThrusts(pnmpc::quatIdentity(), gamma) && quad.allocationRank() == 4 ? 0 : 1;
}
