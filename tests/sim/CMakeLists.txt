# Simulator tests: scenario parser errors, references, plant, metrics, end to end.
if(NOT TARGET pnmpc_sim_dispatch)
  message(STATUS "tests/sim: skipped (pnmpc-sim is not built)")
  return()
endif()
pnmpc_add_test(test_sim
  SOURCES test_scenario_parser.cpp test_reference.cpp test_plant.cpp test_metrics.cpp
          test_end_to_end.cpp
  LIBS pnmpc_sim_dispatch)
target_compile_definitions(test_sim PRIVATE PNMPC_SIM_EXECUTABLE="$<TARGET_FILE:pnmpc-sim>")
add_dependencies(test_sim pnmpc-sim)
