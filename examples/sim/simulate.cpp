// The simulator's one translation unit in pnmpc_sim_dispatch (see controller_registry.hpp).
#include "controller_registry.hpp"
#include "pnmpc/sim/simulator.hpp"

namespace pnmpc::sim {

Summary simulate(const Scenario& s, ControllerHandle& ctrl, const RunOptions& opt) {
  Simulator sim(s, ctrl);
  return sim.run(opt);
}

}  // namespace pnmpc::sim
