find_package(GTest REQUIRED)
include(GoogleTest)

# pnmpc_add_test(<name> SOURCES <src>... [LIBS <lib>...]): one GoogleTest executable whose tests
# ctest discovers. Every test sees PNMPC_SHARED_DIR (the shared data folder, may be absent).
# The discovered tests carry the executable's name as a ctest label, so that a script can run the
# tests of the executables it built (scripts/sanitize.sh: ctest -L).
function(pnmpc_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE pnmpc::core pnmpc_dev_flags GTest::gtest_main ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE PNMPC_SHARED_DIR="${PNMPC_SHARED_DIR}")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS ${name})
endfunction()

set(PNMPC_ALLOC_COUNTER ${CMAKE_CURRENT_SOURCE_DIR}/support/alloc_counter.cpp)

pnmpc_add_subdirs(model core qp perception vision control sim package robustness)
