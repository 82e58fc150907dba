find_package(GTest REQUIRED)
include(GoogleTest)

# pnmpc_add_test(<name> SOURCES <src>... [LIBS <lib>...]): one GoogleTest executable whose tests
# ctest discovers. Every test sees PNMPC_SHARED_DIR (the shared data folder, may be absent).
# The discovered tests carry the executable's name as a ctest label, so that a script can run the
# tests of the executables it built (ctest -L). Target pnmpc_tests builds every test executable
# and the tools the tests run (scripts/sanitize.sh builds only that).
function(pnmpc_add_test name)
  cmake_parse_arguments(ARG "OWN_QP" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  # One unit per executable: its files share the same heavy headers (Eigen, pnmpc, GoogleTest),
  # which GCC would otherwise parse and instantiate once per file.
  set_target_properties(${name} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
  target_link_libraries(${name} PRIVATE pnmpc::core pnmpc_dev_flags GTest::gtest_main ${ARG_LIBS})
  # OWN_QP: the test compiles the QP solver itself (EIGEN_RUNTIME_NO_MALLOC in its units).
  if(NOT ARG_OWN_QP)
    target_link_libraries(${name} PRIVATE pnmpc_qp_prebuilt)
  endif()
  target_compile_definitions(${name} PRIVATE PNMPC_SHARED_DIR="${PNMPC_SHARED_DIR}")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS ${name})
  set_property(GLOBAL APPEND PROPERTY PNMPC_TEST_TARGETS ${name})
endfunction()

set(PNMPC_ALLOC_COUNTER ${CMAKE_CURRENT_SOURCE_DIR}/support/alloc_counter.cpp)

pnmpc_add_subdirs(model core qp perception vision control sim package robustness)

add_custom_target(pnmpc_tests)
get_property(pnmpc_test_targets GLOBAL PROPERTY PNMPC_TEST_TARGETS)
add_dependencies(pnmpc_tests ${pnmpc_test_targets})
foreach(tool pnmpc-qp pnmpc-sim)
  if(TARGET ${tool})
    add_dependencies(pnmpc_tests ${tool})
  endif()
endforeach()
# pnmpc_tests_selected: the test executables named in PNMPC_TEST_SELECTION (those configured
# here), for a script that builds a subset in one parallel build (scripts/sanitize.sh; naming
# several targets to `cmake --build` builds them one after another with Makefiles).
set(PNMPC_TEST_SELECTION "" CACHE STRING "Test executables built by target pnmpc_tests_selected")
add_custom_target(pnmpc_tests_selected)
foreach(t IN LISTS PNMPC_TEST_SELECTION)
  if(TARGET ${t})
    add_dependencies(pnmpc_tests_selected ${t})
  else()
    message(STATUS "pnmpc: PNMPC_TEST_SELECTION: ${t} is not configured here, skipped")
  endif()
endforeach()
