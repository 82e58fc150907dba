// pnmpc-qp FILE.qp...: solves each QP file (format of ../shared/qp/README.md) with pnmpc's
// active-set solver and prints one line per file. Exit status 1 if a file does not parse.
#include <chrono>
#include <cstdio>
#include <string>

#include "pnmpc/core/qp/active_set.hpp"
#include "pnmpc/core/qp/qp_io.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: pnmpc-qp FILE.qp...\n");
    return 2;
  }
  int exit_code = 0;
  std::printf("%-14s %-16s %22s %6s %5s %9s %10s\n", "name", "status", "objective", "iter", "ws",
              "max_kkt", "time_us");
  for (int a = 1; a < argc; ++a) {
    const std::string path = argv[a];
    pnmpc::qp::QpData d;
    std::string error;
    if (!pnmpc::qp::readQp(path, d, &error)) {
      std::fprintf(stderr, "pnmpc-qp: %s\n", error.c_str());
      exit_code = 1;
      continue;
    }
    std::string name = path.substr(path.find_last_of('/') + 1);
    if (name.size() > 3 && name.compare(name.size() - 3, 3, ".qp") == 0) {
      name.resize(name.size() - 3);
    }
    pnmpc::qp::QpSettings settings;
    settings.max_iterations = 20000;
    pnmpc::qp::ActiveSetQp<> solver(int(d.H.rows()), int(d.A.rows()), settings);
    const pnmpc::qp::QpStatus st = solver.solve(d.H, d.g, d.A, d.lb, d.ub, d.lbA, d.ubA);
    const pnmpc::qp::QpInfo& info = solver.info();
    std::printf("%-14s %-16s %22.13e %6d %5d %9.2e %10.1f\n", name.c_str(), pnmpc::qp::toString(st),
                info.objective + d.objective_constant, info.iterations, info.working_set_size,
                info.maxResidual(), info.solve_time_us);
  }
  return exit_code;
}
