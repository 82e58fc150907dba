// Run-time dispatch of pnmpc-sim to the compiled controller configurations.
#pragma once

#include <memory>
#include <string>

#include "pnmpc/sim/controller_handle.hpp"
#include "pnmpc/sim/scenario.hpp"

namespace pnmpc::sim {

/// The controller the scenario asks for: the baseline, or the compiled
/// PerceptiveController<rotors, pairs, horizon, state_dependent_rates>. Throws
/// std::invalid_argument naming the supported configurations when it is not compiled in.
std::unique_ptr<ControllerHandle> makeController(const Scenario& s);

/// "rotors {4, 6, 8} x pairs {1, 2, 3} x horizon {10, 20} ..." for messages and --help.
std::string supportedConfigurations();

}  // namespace pnmpc::sim
