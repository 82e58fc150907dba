// Run-time dispatch of pnmpc-sim to the compiled controller configurations.
#pragma once

#include <memory>
#include <string>

#include "pnmpc/sim/controller_handle.hpp"
#include "pnmpc/sim/metrics.hpp"
#include "pnmpc/sim/run_options.hpp"
#include "pnmpc/sim/scenario.hpp"

namespace pnmpc::sim {

/// The controller the scenario asks for: the baseline, or the compiled
/// PerceptiveController<rotors, pairs, horizon, state_dependent_rates>. Throws
/// std::invalid_argument naming the supported configurations when it is not compiled in.
std::unique_ptr<ControllerHandle> makeController(const Scenario& s);

/// "rotors {4, 6, 8} x pairs {1, 2, 3} x horizon {10, 20} ..." for messages and --help.
std::string supportedConfigurations();

/// Simulator(s, ctrl).run(opt), compiled once in pnmpc_sim_dispatch: pnmpc-sim and the simulator
/// tests call this and include this header instead of pnmpc/sim/simulator.hpp (69-74 CPU-s each
/// to emit the simulator under ASan + UBSan with every check, clang 14; 20-25 s of GCC -O2 only
/// to parse its inline bodies). Throws what the simulator throws.
Summary simulate(const Scenario& s, ControllerHandle& ctrl, const RunOptions& opt);

}  // namespace pnmpc::sim
