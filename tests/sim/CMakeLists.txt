# Simulator tests: scenario parser errors, references, plant, metrics, end to end.
if(NOT TARGET pnmpc_sim_dispatch)
  message(STATUS "tests/sim: skipped (pnmpc-sim is not built)")
  return()
endif()
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
# test_sim_units needs no compiled controller (quick to build, in scripts/sanitize.sh);
# test_sim runs the end-to-end tests against pnmpc_sim_dispatch's configurations.
pnmpc_add_test(test_sim_units
  SOURCES test_scenario_parser.cpp test_reference.cpp test_plant.cpp test_metrics.cpp
  LIBS pnmpc::vision yaml-cpp nlohmann_json::nlohmann_json)
pnmpc_add_test(test_sim SOURCES test_end_to_end.cpp LIBS pnmpc_sim_dispatch)
target_compile_definitions(test_sim PRIVATE PNMPC_SIM_EXECUTABLE="$<TARGET_FILE:pnmpc-sim>")
add_dependencies(test_sim pnmpc-sim)
# Fault scenarios of the robustness issue (a few seconds each, run in parallel with test_sim).
pnmpc_add_test(test_sim_faults SOURCES test_faults.cpp LIBS pnmpc_sim_dispatch)
