// Options of one simulator run (Simulator::run, simulate()), apart from the simulator so that a
// caller of the compiled simulate() need not parse the simulator's header.
#pragma once

#include <iosfwd>

namespace pnmpc::sim {

struct RunOptions {
  bool progress = true;         ///< a progress line on stderr
  std::ostream* csv = nullptr;  ///< log.csv destination (none when null)
};

}  // namespace pnmpc::sim
