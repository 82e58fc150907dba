// End to end: a short scenario through the simulator (in process) and through the pnmpc-sim
// executable, checking the summary. The NMPC runs are skipped when this build has no
// PerceptiveController (control/controller.hpp absent at configure time); the baseline runs
// always, so the simulator itself is always exercised.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>

#include "controller_registry.hpp"
#include "pnmpc/sim/perceptive_adapter.hpp"
#include "pnmpc/sim/scenario_yaml.hpp"
#include "sim/sim_fixtures.hpp"

namespace pnmpc::sim {
namespace {

std::unique_ptr<ControllerHandle> makeOrSkip(const Scenario& s) {
  try {
    return makeController(s);
  } catch (const std::invalid_argument& e) {
    return nullptr;
  }
}

TEST(EndToEnd, BaselineRunProducesAConsistentSummaryAndLog) {
  const Scenario s = parseScenario(test::baseScenarioYaml("baseline", 2.0), "e2e.yaml");
  auto ctrl = makeController(s);
  std::ostringstream csv;
  RunOptions opt;
  opt.progress = false;
  opt.csv = &csv;
  const Summary sum = simulate(s, *ctrl, opt);
  EXPECT_EQ(sum.steps, 1000);  // 2 s at 500 Hz
  EXPECT_EQ(sum.qp_failures, 0);
  EXPECT_EQ(sum.thrust_bound_violation, 0.0);
  EXPECT_EQ(sum.rate_bound_violation, 0.0);
  EXPECT_LT(sum.position_rmse, 0.2);
  EXPECT_GT(sum.position_rmse, 0.0);
  // A 0.3 m sidestep keeps both markers in view even without perception awareness.
  EXPECT_LE(sum.fov_max_violation, 0.0);
  EXPECT_DOUBLE_EQ(sum.visible_fraction, 1.0);
  EXPECT_TRUE(sum.kinds.empty());  // the baseline solves no QP: no step kinds
  ASSERT_EQ(sum.pairs.size(), 2u);
  for (const PairSummary& p : sum.pairs) {
    EXPECT_GT(p.reproj_paper.count, 500);
    EXPECT_GT(p.reproj_paper.mean, 0.0);
    EXPECT_LT(p.reproj_paper.mean, 5.0);  // pixels
    EXPECT_GT(p.reproj_isotropic.count, 500);
    EXPECT_GT(p.reproj_marginal.count, 500);
  }
  // The log: a header and one row per step, all with the header's column count.
  std::istringstream in(csv.str());
  std::string line;
  std::getline(in, line);
  const auto cols = std::count(line.begin(), line.end(), ',');
  long rows = 0;
  while (std::getline(in, line)) {
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), cols);
    ++rows;
  }
  EXPECT_EQ(rows, 1000);
  // Deterministic for a fixed seed.
  auto ctrl2 = makeController(s);
  opt.csv = nullptr;
  const Summary again = simulate(s, *ctrl2, opt);
  EXPECT_DOUBLE_EQ(again.position_rmse, sum.position_rmse);
  EXPECT_DOUBLE_EQ(again.pairs[1].reproj_paper.mean, sum.pairs[1].reproj_paper.mean);
}

TEST(EndToEnd, NmpcShortScenarioKeepsBothFeaturesAndTheBounds) {
  const Scenario s = parseScenario(test::baseScenarioYaml("nmpc", 2.0), "e2e.yaml");
  auto ctrl = makeOrSkip(s);
  if (!ctrl) GTEST_SKIP() << "no NMPC in this build: " << supportedConfigurations();
  RunOptions opt;
  opt.progress = false;
  const Summary sum = simulate(s, *ctrl, opt);
  EXPECT_EQ(sum.steps, 1000);
  EXPECT_EQ(sum.qp_failures, 0);
  EXPECT_LE(sum.fov_max_violation, 0.0);
  EXPECT_EQ(sum.thrust_bound_violation, 0.0);
  EXPECT_EQ(sum.rate_bound_violation, 0.0);
  EXPECT_LT(sum.position_rmse, 0.3);
  EXPECT_GT(sum.solve_time_us.p50, 0.0);
  // Every step has one kind; with the default riccati_shortcut most are Riccati steps.
  ASSERT_EQ(sum.kinds.size(), std::size_t(kNumStepKinds));
  long counted = 0;
  for (const KindSummary& k : sum.kinds) counted += k.steps;
  EXPECT_EQ(counted, sum.steps);
  const long riccati =
      sum.kinds[kindIndex(StepKind::Riccati)].steps + sum.kinds[kindIndex(StepKind::Held)].steps;
  EXPECT_GT(riccati, sum.steps / 2);
}

// The scenario's controller.qp_start and riccati_* keys reach the controller's RtiSettings.
TEST(EndToEnd, TheScenarioChoosesTheQpStartAndTheRiccatiSettings) {
  using C = PerceptiveController<4, 2, 20>;
  const std::pair<const char*, QpStart> starts[] = {{"factored", QpStart::Factored},
                                                    {"hot", QpStart::Hot},
                                                    {"warm", QpStart::Warm},
                                                    {"cold", QpStart::Cold}};
  for (const auto& [name, start] : starts) {
    std::string yaml = test::baseScenarioYaml("nmpc", 1.0);
    const std::string at = "  horizon: 20";
    yaml.replace(yaml.find(at), at.size(), at + "\n  qp_start: " + name);
    EXPECT_EQ(controllerConfig<C>(parseScenario(yaml, "start.yaml")).rti.qp_start, start) << name;
  }
  EXPECT_EQ(controllerConfig<C>(parseScenario(test::baseScenarioYaml("nmpc", 1.0), "e2e.yaml"))
                .rti.qp_start,
            RtiSettings{}.qp_start);
  // And controller.riccati_shortcut its riccati_shortcut.
  std::string yaml = test::baseScenarioYaml("nmpc", 1.0);
  const std::string at = "  horizon: 20";
  yaml.replace(yaml.find(at), at.size(), at + "\n  riccati_shortcut: false");
  EXPECT_FALSE(controllerConfig<C>(parseScenario(yaml, "riccati.yaml")).rti.riccati_shortcut);
  EXPECT_TRUE(controllerConfig<C>(parseScenario(test::baseScenarioYaml("nmpc", 1.0), "e2e.yaml"))
                  .rti.riccati_shortcut);
  // And controller.riccati_max_rows, riccati_max_changes theirs.
  std::string held = test::baseScenarioYaml("nmpc", 1.0);
  held.replace(held.find(at), at.size(), at + "\n  riccati_max_rows: 5\n  riccati_max_changes: 1");
  const C::Config cfg = controllerConfig<C>(parseScenario(held, "held.yaml"));
  EXPECT_EQ(cfg.rti.riccati_max_rows, 5);
  EXPECT_EQ(cfg.rti.riccati_max_changes, 1);
  const C::Config def =
      controllerConfig<C>(parseScenario(test::baseScenarioYaml("nmpc", 1.0), "e2e.yaml"));
  EXPECT_EQ(def.rti.riccati_max_rows, RtiSettings{}.riccati_max_rows);
  EXPECT_EQ(def.rti.riccati_max_changes, RtiSettings{}.riccati_max_changes);
}

TEST(EndToEnd, UnsupportedConfigurationNamesWhatIsSupported) {
  std::string yaml = test::baseScenarioYaml("nmpc", 1.0);
  yaml.replace(yaml.find("horizon: 20"), 11, "horizon: 13");
  const Scenario s = parseScenario(yaml, "e2e.yaml");
  try {
    makeController(s);
    FAIL() << "horizon 13 accepted";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("horizon = 13"), std::string::npos) << msg;
    EXPECT_NE(msg.find("supported"), std::string::npos) << msg;
  }
}

#ifdef PNMPC_SIM_EXECUTABLE
int runTool(const std::string& args, std::string& output) {
  const std::string log =
      (std::filesystem::temp_directory_path() / "pnmpc_sim_test_out.txt").string();
  const int rc =
      std::system((std::string(PNMPC_SIM_EXECUTABLE) + " " + args + " >" + log + " 2>&1").c_str());
  std::ifstream f(log);
  std::stringstream ss;
  ss << f.rdbuf();
  output = ss.str();
  return WEXITSTATUS(rc);
}

TEST(EndToEnd, CommandLineWritesTheSummaryAndRejectsBadFiles) {
  const auto dir = std::filesystem::temp_directory_path() / "pnmpc_sim_e2e";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  {
    std::ofstream(dir / "ok.yaml") << test::baseScenarioYaml("baseline", 1.0);
    std::string bad = test::baseScenarioYaml("baseline", 1.0);
    bad.replace(bad.find("horizon: 20"), 11, "horizon: twenty");
    std::ofstream(dir / "bad.yaml") << bad;
  }
  std::string out;
  ASSERT_EQ(
      runTool((dir / "ok.yaml").string() + " --out " + (dir / "run").string() + " --quiet", out), 0)
      << out;
  EXPECT_NE(out.find("fov_max_violation"), std::string::npos) << out;
  std::ifstream js(dir / "run" / "summary.json");
  ASSERT_TRUE(js.good());
  const nlohmann::json j = nlohmann::json::parse(js);
  for (const char* key :
       {"fov_max_violation", "visible_fraction", "thrust_bound_violation", "rate_bound_violation",
        "position_rmse", "solve_time_us", "qp_failures", "steps", "features"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["steps"].get<long>(), 500);
  EXPECT_EQ(j["features"].size(), 2u);
  EXPECT_TRUE(j["features"][0]["reprojection_error_px"].contains("with_covariance"));
  EXPECT_TRUE(std::filesystem::exists(dir / "run" / "log.csv"));

  EXPECT_EQ(runTool((dir / "bad.yaml").string() + " --out " + (dir / "run2").string(), out), 2);
  EXPECT_NE(out.find("controller.horizon"), std::string::npos) << out;
  EXPECT_NE(out.find("bad.yaml:"), std::string::npos) << out;
  EXPECT_EQ(runTool("--out " + (dir / "run3").string(), out), 2);  // no scenario: usage
  EXPECT_NE(out.find("usage"), std::string::npos) << out;
}

// --plot (the README's main job) runs scripts/plot_sim.py on the files the tool has just
// written: summary.json must be complete by then (it was still in the stream's buffer, and the
// plotting failed on an empty file).
TEST(EndToEnd, CommandLinePlotsTheRunItWrote) {
  if (std::system("/usr/bin/python3 -c 'import matplotlib, numpy' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "no /usr/bin/python3 with matplotlib and numpy (python3-matplotlib)";
  const auto dir = std::filesystem::temp_directory_path() / "pnmpc_sim_e2e_plot";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "ok.yaml") << test::baseScenarioYaml("baseline", 0.5);
  std::string out;
  ASSERT_EQ(
      runTool((dir / "ok.yaml").string() + " --out " + (dir / "run").string() + " --quiet --plot",
              out),
      0)
      << out;
  EXPECT_EQ(out.find("plotting failed"), std::string::npos) << out;
  EXPECT_TRUE(std::filesystem::exists(dir / "run" / "path_xy.png")) << out;
}
#endif

}  // namespace
}  // namespace pnmpc::sim
