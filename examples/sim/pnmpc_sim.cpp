// pnmpc-sim SCENARIO.yaml --out DIR [--plot] [--quiet]: runs a closed-loop simulation and writes
// DIR/log.csv and DIR/summary.json (docs/scenarios.md).
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <string>

#include "controller_registry.hpp"
#include "pnmpc/sim/scenario_yaml.hpp"
#include "pnmpc/sim/sim_log.hpp"

namespace {

void usage(std::ostream& o) {
  o << "usage: pnmpc-sim SCENARIO.yaml --out DIR [--plot] [--quiet]\n"
       "  runs the scenario in closed loop; writes DIR/log.csv and DIR/summary.json\n"
       "  --plot   also make the PNG figures (scripts/plot_sim.py, matplotlib)\n"
       "  --quiet  no progress line\n"
       "compiled NMPC configurations: "
    << pnmpc::sim::supportedConfigurations() << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenario_path, out_dir;
  bool plot = false, quiet = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) {
      out_dir = argv[++i];
    } else if (a == "--plot") {
      plot = true;
    } else if (a == "--quiet") {
      quiet = true;
    } else if (a == "-h" || a == "--help") {
      usage(std::cout);
      return 0;
    } else if (!a.empty() && a[0] != '-' && scenario_path.empty()) {
      scenario_path = a;
    } else {
      std::cerr << "pnmpc-sim: unexpected argument '" << a << "'\n";
      usage(std::cerr);
      return 2;
    }
  }
  if (scenario_path.empty() || out_dir.empty()) {
    usage(std::cerr);
    return 2;
  }
  using namespace pnmpc::sim;
  try {
    const Scenario s = loadScenario(scenario_path);
    std::unique_ptr<ControllerHandle> ctrl = makeController(s);
    std::filesystem::create_directories(out_dir);
    std::ofstream csv(out_dir + "/log.csv");
    if (!csv) throw std::runtime_error("cannot write " + out_dir + "/log.csv");
    RunOptions opt;
    opt.progress = !quiet;
    opt.csv = &csv;
    const Summary sum = simulate(s, *ctrl, opt);
    csv.close();
    nlohmann::json j = summaryJson(sum);
    j["scenario"] = s.name;
    j["scenario_file"] = s.source;
    j["controller"] = ctrl->name();
    j["rotors"] = ctrl->numRotors();
    j["pairs"] = ctrl->numPairs();
    j["horizon"] = ctrl->horizon();
    j["dt"] = ctrl->dt();
    j["control_rate_hz"] = s.controller.rate;
    j["duration_s"] = s.duration;
    j["seed"] = s.seed;
    j["limits"] = {{"gamma_min", s.vehicle.limits.gamma_min},
                   {"gamma_max", s.vehicle.limits.gamma_max}};
    std::ofstream js(out_dir + "/summary.json");
    js << std::setw(2) << j << "\n";
    js.close();  // flushed before scripts/plot_sim.py reads it (--plot)
    if (!js) throw std::runtime_error("cannot write " + out_dir + "/summary.json");
    std::cout << std::setprecision(4) << "pnmpc-sim: " << s.name << " (" << ctrl->name() << ", "
              << ctrl->numRotors() << " rotors, " << ctrl->numPairs()
              << " pairs, N = " << ctrl->horizon() << "), " << sum.steps << " steps\n"
              << "  fov_max_violation      " << sum.fov_max_violation << "  ("
              << (sum.fov_max_violation <= 0.0 ? "always visible" : "left the FoV") << ")\n"
              << "  visible_fraction       " << sum.visible_fraction << "\n"
              << "  thrust_bound_violation " << sum.thrust_bound_violation << " N\n"
              << "  rate_bound_violation   " << sum.rate_bound_violation << " N/s\n"
              << "  position_rmse          " << sum.position_rmse << " m\n"
              << "  solve_time_us          p50 " << sum.solve_time_us.p50 << "  p95 "
              << sum.solve_time_us.p95 << "  p99 " << sum.solve_time_us.p99 << "  max "
              << sum.solve_time_us.max << "\n"
              << "  qp_failures            " << sum.qp_failures << " (softened steps "
              << sum.softened_steps << ", visibility-recovery steps " << sum.recovery_steps
              << ")\n";
    for (int i = 0; i < static_cast<int>(sum.kinds.size()); ++i) {
      const KindSummary& k = sum.kinds[static_cast<std::size_t>(i)];
      std::cout << "  " << std::left << std::setw(9) << toString(kindAt(i)) << std::right
                << " steps " << std::setw(6) << k.steps << "  solve_time_us p50 "
                << k.solve_time_us.p50 << "  p95 " << k.solve_time_us.p95 << "  p99 "
                << k.solve_time_us.p99 << "  max " << k.solve_time_us.max << "\n";
    }
    if (!sum.declines.empty()) {
      std::cout << "  condensed because     ";
      for (int i = 1; i < pnmpc::kNumRiccatiDeclines; ++i)
        if (sum.declines[static_cast<std::size_t>(i)] > 0)
          std::cout << " " << toString(declineAt(i)) << " "
                    << sum.declines[static_cast<std::size_t>(i)];
      std::cout << "\n";
    }
    for (std::size_t k = 0; k < sum.pairs.size(); ++k) {
      const PairSummary& p = sum.pairs[k];
      std::cout << "  pair " << k << ": reprojection px  Sigma_M " << p.reproj_paper.mean << " +- "
                << p.reproj_paper.std << "  isotropic " << p.reproj_isotropic.mean << " +- "
                << p.reproj_isotropic.std << "  marginal " << p.reproj_marginal.mean << " +- "
                << p.reproj_marginal.std << "\n";
    }
    std::cout << "  wrote " << out_dir << "/log.csv, " << out_dir << "/summary.json\n";
    if (plot) {
      const std::string cmd = "/usr/bin/python3 \"" + std::string(PNMPC_SOURCE_DIR) +
                              "/scripts/plot_sim.py\" \"" + out_dir + "\"";
      if (std::system(cmd.c_str()) != 0) {
        std::cerr << "pnmpc-sim: plotting failed (" << cmd << ")\n";
        return 1;
      }
    }
  } catch (const ScenarioError& e) {
    std::cerr << "pnmpc-sim: " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "pnmpc-sim: " << scenario_path << ": " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "pnmpc-sim: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
