// The scenario parser's contract: a valid file parses to the documented values; every malformed
// one is a ScenarioError naming its field and line.
#include <gtest/gtest.h>

#include <string>

#include "pnmpc/sim/scenario_yaml.hpp"
#include "sim/sim_fixtures.hpp"

namespace pnmpc::sim {
namespace {

// 1-based line of the first occurrence of needle.
int lineOf(const std::string& text, const std::string& needle) {
  const std::size_t at = text.find(needle);
  EXPECT_NE(at, std::string::npos) << needle;
  int line = 1;
  for (std::size_t i = 0; i < at && i < text.size(); ++i) line += text[i] == '\n';
  return line;
}

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const std::size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

TEST(ScenarioParser, ParsesTheBaseScenario) {
  const Scenario s = parseScenario(test::baseScenarioYaml(), "base.yaml");
  EXPECT_EQ(s.name, "test_two_pairs");
  EXPECT_DOUBLE_EQ(s.duration, 2.0);
  EXPECT_EQ(s.seed, 3u);
  EXPECT_EQ(s.vehicle.rotors.size(), 4u);
  EXPECT_DOUBLE_EQ(s.vehicle.mass, 1.3);
  EXPECT_DOUBLE_EQ(s.plant.mass_scale, 1.02);
  EXPECT_DOUBLE_EQ(s.plant.inertia_scale, 1.0);  // documented default
  EXPECT_DOUBLE_EQ(s.plant.thrust_efficiency[1], 0.99);
  ASSERT_EQ(s.cameras.size(), 2u);
  EXPECT_DOUBLE_EQ(s.cameras[0].rate, 30.0);  // default
  EXPECT_EQ(s.cameras[1].detector, DetectorKind::Geometric);
  EXPECT_NEAR(s.cameras[1].config.fov_margin, 2.0 * 3.14159265358979 / 180.0, 1e-12);
  ASSERT_EQ(s.pairs.size(), 2u);
  EXPECT_EQ(s.pairs[1].camera, 1);
  EXPECT_EQ(s.pairs[1].marker, 1);
  EXPECT_DOUBLE_EQ(s.markers[0].R_WM.col(2).x(), -1.0);
  EXPECT_EQ(s.controller.horizon, 20);
  EXPECT_DOUBLE_EQ(s.controller.rate, 500.0);
  EXPECT_EQ(s.controller.qp_start, "factored");  // default
  EXPECT_TRUE(s.controller.riccati_shortcut);    // default
  EXPECT_DOUBLE_EQ(s.controller.weights.position.z(), 5.0);
  EXPECT_DOUBLE_EQ(s.controller.weights.attitude.x(), GtmrWeights{}.attitude.x());
  ASSERT_EQ(s.reference.waypoints.size(), 2u);
  EXPECT_DOUBLE_EQ(s.reference.waypoints[1].p.y(), 0.3);
  EXPECT_DOUBLE_EQ(s.initial_position.z(), 1.0);  // from the first waypoint
}

struct BadCase {
  const char* name;
  std::string yaml;
  std::string field;
  std::string line_of;  ///< the error's line is the line of this text ("" for line 1)
};

std::vector<BadCase> badCases() {
  const std::string b = test::baseScenarioYaml();
  std::vector<BadCase> c;
  c.push_back({"missing_duration", replaced(b, "duration: 2.000000\n", ""), "duration", ""});
  c.push_back({"duration_wrong_type", replaced(b, "duration: 2.000000", "duration: fast"),
               "duration", "duration: fast"});
  c.push_back({"negative_mass",
               replaced(b, "preset: quadrotor_x\n", "preset: quadrotor_x\n  mass: -1\n"),
               "vehicle.mass", "mass: -1"});
  c.push_back({"unknown_top_level_key", replaced(b, "seed: 3", "seed: 3\ndurations: 3"),
               "durations", "durations: 3"});
  c.push_back({"unknown_intrinsics_key",
               replaced(b, "{fx: 400, fy: 400, cx: 320", "{fxx: 1, fx: 400, fy: 400, cx: 320"),
               "cameras[0].intrinsics.fxx", "fxx: 1"});
  c.push_back({"bad_preset", replaced(b, "preset: quadrotor_x", "preset: quadcopter"),
               "vehicle.preset", "preset: quadcopter"});
  c.push_back(
      {"cx_outside_image",
       replaced(
           b, "cx: 320, cy: 240, width: 640, height: 480}\n    extrinsics:\n      R_BC: [[0, 0, 1]",
           "cx: 700, cy: 240, width: 640, height: 480}\n    extrinsics:\n      R_BC: [[0, 0, 1]"),
       "cameras[0].intrinsics.cx", "cx: 700"});
  c.push_back({"R_BC_not_a_rotation",
               replaced(b, "R_BC: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]",
                        "R_BC: [[0, 0, 1], [-1, 0, 0], [0, 1, 0]]"),
               "cameras[0].extrinsics.R_BC", "R_BC: [[0, 0, 1], [-1, 0, 0], [0, 1, 0]]"});
  c.push_back({"p_BC_two_numbers", replaced(b, "p_BC: [0.1, 0.0, 0.0]", "p_BC: [0.1, 0.0]"),
               "cameras[0].extrinsics.p_BC", "p_BC: [0.1, 0.0]"});
  c.push_back({"pair_unknown_camera",
               replaced(b, "{camera: front, marker: wall}", "{camera: back, marker: wall}"),
               "pairs[0].camera", "{camera: back"});
  c.push_back(
      {"marker_id_out_of_range", replaced(b, "id: 1,", "id: 99,"), "markers[0].id", "id: 99"});
  c.push_back({"duplicate_marker_id", replaced(b, "    id: 2\n", "    id: 1\n"), "markers[1].id",
               "    id: 1\n"});
  c.push_back({"unknown_detector", replaced(b, "detector: geometric", "detector: sonar"),
               "cameras[0].detector", "detector: sonar"});
  c.push_back({"fractional_horizon", replaced(b, "horizon: 20", "horizon: 2.5"),
               "controller.horizon", "horizon: 2.5"});
  c.push_back({"unknown_qp_start",
               replaced(b, "  horizon: 20", "  horizon: 20\n  qp_start: lukewarm"),
               "controller.qp_start", "qp_start: lukewarm"});
  c.push_back({"waypoint_times_not_increasing", replaced(b, "{t: 1.5,", "{t: 0.1,"),
               "reference.waypoints[1].t", "{t: 0.1,"});
  // A missing key is reported at the first line of its enclosing mapping.
  c.push_back({"missing_reference_type", replaced(b, "  type: waypoints\n", ""), "reference.type",
               "  waypoints:\n"});
  c.push_back({"nan_rate",
               replaced(b, "    detector: geometric", "    detector: geometric\n    rate: .nan"),
               "cameras[0].rate", "rate: .nan"});
  c.push_back({"efficiency_count", replaced(b, "[1.0, 0.99, 1.0, 1.01]", "[1.0, 0.99]"),
               "plant.thrust_efficiency", "thrust_efficiency"});
  c.push_back({"bool_wrong", replaced(b, "fov_constraint: true", "fov_constraint: maybe"),
               "pairs[1].fov_constraint", "fov_constraint: maybe"});
  c.push_back({"negative_weight", replaced(b, "position: [30, 30, 5]", "position: [-30, 30, 5]"),
               "controller.weights.position[0]", "position: [-30, 30, 5]"});
  c.push_back({"syntax_error", replaced(b, "pairs:\n", "pairs: [\n"), "(syntax)", ""});
  c.push_back({"rates_kind_mismatch",
               replaced(b, "  horizon: 20", "  horizon: 20\n  state_dependent_rates: true"),
               "controller.state_dependent_rates", "state_dependent_rates: true"});
  c.push_back(
      {"empty_markers",
       replaced(
           b,
           "markers:\n  - {name: wall, id: 1, size: 0.3, position: [3.0, 0.0, 1.2], normal: [-1, "
           "0, 0]}\n  - name: ground\n    id: 2\n    size: 0.2\n    position: [0.0, 0.0, 0.0]\n",
           "markers: []\n"),
       "markers", "markers: []"});
  c.push_back({"back_and_forth_without_period",
               replaced(b, "    position: [0.0, 0.0, 0.0]\n",
                        "    position: [0.0, 0.0, 0.0]\n    motion: {type: back_and_forth, "
                        "amplitude: [1, 0, 0]}\n"),
               "markers[1].motion.period", "motion: {type: back_and_forth"});
  c.push_back(
      {"zero_marker_size", replaced(b, "size: 0.3", "size: 0"), "markers[0].size", "size: 0,"});
  c.push_back({"missing_cameras", replaced(b, "cameras:\n", "cameras_list:\n"), "cameras", ""});
  return c;
}

TEST(ScenarioParser, EveryMalformedFileNamesItsFieldAndLine) {
  const std::vector<BadCase> cases = badCases();
  ASSERT_GE(cases.size(), 15u);
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.name);
    try {
      parseScenario(c.yaml, "bad.yaml");
      ADD_FAILURE() << "accepted";
    } catch (const ScenarioError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(e.field(), c.field) << msg;
      EXPECT_NE(msg.find(c.field), std::string::npos) << msg;
      if (!c.line_of.empty()) {
        const int line = lineOf(c.yaml, c.line_of);
        EXPECT_EQ(e.line(), line) << msg;
        EXPECT_NE(msg.find("bad.yaml:" + std::to_string(line) + ":"), std::string::npos) << msg;
      } else {
        EXPECT_GE(e.line(), 1) << msg;
      }
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not a ScenarioError: " << e.what();
    }
  }
}

TEST(ScenarioParser, ReadsEveryQpStartAndTheRiccatiSettings) {
  for (const char* name : {"factored", "hot", "warm", "cold"}) {
    const Scenario s = parseScenario(replaced(test::baseScenarioYaml(), "  horizon: 20",
                                              std::string("  horizon: 20\n  qp_start: ") + name),
                                     "start.yaml");
    EXPECT_EQ(s.controller.qp_start, name);
  }
  const Scenario off = parseScenario(replaced(test::baseScenarioYaml(), "  horizon: 20",
                                              "  horizon: 20\n  riccati_shortcut: false"),
                                     "riccati.yaml");
  EXPECT_FALSE(off.controller.riccati_shortcut);
  const Scenario held =
      parseScenario(replaced(test::baseScenarioYaml(), "  horizon: 20",
                             "  horizon: 20\n  riccati_max_rows: 0\n  riccati_max_changes: 9"),
                    "held.yaml");
  EXPECT_EQ(held.controller.riccati_max_rows, 0);
  EXPECT_EQ(held.controller.riccati_max_changes, 9);
  const Scenario defaults = parseScenario(test::baseScenarioYaml(), "defaults.yaml");
  EXPECT_EQ(defaults.controller.riccati_max_rows, 32);
  EXPECT_EQ(defaults.controller.riccati_max_changes, 4);
  for (const char* bad :
       {"  riccati_max_rows: 33", "  riccati_max_rows: -1", "  riccati_max_changes: -2"}) {
    try {
      parseScenario(
          replaced(test::baseScenarioYaml(), "  horizon: 20", std::string("  horizon: 20\n") + bad),
          "bad.yaml");
      ADD_FAILURE() << "accepted" << bad;
    } catch (const ScenarioError& e) {
      const std::string key = std::string(bad).substr(2, std::string(bad).find(':') - 2);
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

// Found by tests/fuzz/fuzz_scenario: an empty (or null) document gave a ScenarioError with an empty
// field and the message "FILE:1: : (root) the scenario is empty".
TEST(ScenarioParser, AnEmptyScenarioNamesTheRoot) {
  for (const std::string text : {"", "\n", "~\n", "# only a comment\n"}) {
    SCOPED_TRACE(text);
    try {
      parseScenario(text, "empty.yaml");
      ADD_FAILURE() << "accepted";
    } catch (const ScenarioError& e) {
      EXPECT_EQ(e.field(), "(root)");
      EXPECT_EQ(e.line(), 1);
      EXPECT_EQ(std::string(e.what()), "empty.yaml:1: (root): the scenario is empty");
    }
  }
}

// Found by tests/fuzz/fuzz_scenario (CI, session 4): a list as a key of a flow mapping
// ("normal: ,[ 01-, 0]" inside {...}) made yaml-cpp throw its own TypedBadConversion out of the
// unknown-key check.
TEST(ScenarioParser, AListAsAKeyIsAScenarioError) {
  std::string text = test::baseScenarioYaml("baseline", 1.0);
  const std::string key = "normal: [-1, 0, 0]}";
  const auto at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, key.size(), "normal: ,[ 01-, 0]}");
  try {
    parseScenario(text, "key.yaml");
    ADD_FAILURE() << "accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("key.yaml:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("key must be a name"), std::string::npos) << e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not a ScenarioError: " << e.what();
  }
}

TEST(ScenarioParser, UnreadableFileIsAnError) {
  EXPECT_THROW(loadScenario("/nonexistent/scenario.yaml"), ScenarioError);
}

}  // namespace
}  // namespace pnmpc::sim
