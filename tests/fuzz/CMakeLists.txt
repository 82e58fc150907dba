# libFuzzer targets (clang only): the QP solver on byte-built problems, the .qp reader and the
# scenario parser. Each is built with -fsanitize=fuzzer,address,undefined; scripts/fuzz.sh
# builds and runs them, docs/robustness.md describes the oracles.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "PNMPC_BUILD_FUZZERS needs clang (libFuzzer), got ${CMAKE_CXX_COMPILER_ID}"
                      " (configure with CC=clang CXX=clang++)")
endif()

# Every UBSan check (the fuzzers are small; the suite's sanitized build skips five, see
# cmake/pnmpcWarnings.cmake); line tables are enough for a symbolised report.
set(PNMPC_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
                     -fno-omit-frame-pointer -gline-tables-only -O1)

# pnmpc_add_fuzzer(<name> SOURCES <src>... [LIBS <lib>...])
function(pnmpc_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE pnmpc::core ${ARG_LIBS})
  target_compile_options(${name} PRIVATE -Wall -Wextra -Wpedantic ${PNMPC_FUZZ_FLAGS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  add_dependencies(pnmpc_fuzzers ${name})
endfunction()
# pnmpc_fuzzers: every fuzz target, in one parallel build (scripts/fuzz.sh).
add_custom_target(pnmpc_fuzzers)

pnmpc_add_fuzzer(fuzz_qp SOURCES fuzz_qp.cpp)
pnmpc_add_fuzzer(fuzz_qp_file SOURCES fuzz_qp_file.cpp)

find_package(yaml-cpp QUIET)
if(yaml-cpp_FOUND)
  pnmpc_add_fuzzer(fuzz_scenario SOURCES fuzz_scenario.cpp LIBS yaml-cpp)
else()
  message(STATUS "fuzz_scenario: not built (needs yaml-cpp)")
endif()
