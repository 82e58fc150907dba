cmake_minimum_required(VERSION 3.16)
project(pnmpc VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Perception-aware motor-level NMPC for generically tilted multirotors")

if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(PNMPC_TOP_LEVEL ON)
else()
  set(PNMPC_TOP_LEVEL OFF)
endif()

option(PNMPC_BUILD_TESTS "Build the GoogleTest suites" ${PNMPC_TOP_LEVEL})
option(PNMPC_BUILD_BENCHMARKS "Build the Google Benchmark microbenchmarks" ${PNMPC_TOP_LEVEL})
option(PNMPC_BUILD_CONTROLLER_BENCHMARKS
       "With PNMPC_BUILD_BENCHMARKS: also bench_controller (seven controller configurations)" ON)
option(PNMPC_BUILD_EXAMPLES "Build the examples and command-line tools" ${PNMPC_TOP_LEVEL})
option(PNMPC_WITH_VISION "Provide pnmpc::vision (needs OpenCV with the aruco module)" ON)
option(PNMPC_WERROR "Treat compiler warnings as errors" OFF)
option(PNMPC_NATIVE "Compile tests, benchmarks and examples with -march=native" ON)
option(PNMPC_SANITIZE "Build tests with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PNMPC_BUILD_FUZZERS "Build the libFuzzer targets of tests/fuzz/ (clang only)" OFF)
set(PNMPC_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH
    "Folder with the shared test data (qp/, qpseq/); tests that need it skip when absent")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# pnmpc::core: the generic optimal-control core, the aircraft model, perception maths and the
# controller. Eigen only.
add_library(pnmpc_core INTERFACE)
add_library(pnmpc::core ALIAS pnmpc_core)
set_target_properties(pnmpc_core PROPERTIES EXPORT_NAME core)
target_include_directories(pnmpc_core INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pnmpc_core INTERFACE Eigen3::Eigen)
target_compile_features(pnmpc_core INTERFACE cxx_std_17)
set(PNMPC_EXPORTED_TARGETS pnmpc_core)

# pnmpc::vision: ArUco detection, PnP and the synthetic camera. Adds OpenCV.
if(PNMPC_WITH_VISION)
  find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc calib3d aruco)
  add_library(pnmpc_vision INTERFACE)
  add_library(pnmpc::vision ALIAS pnmpc_vision)
  set_target_properties(pnmpc_vision PROPERTIES EXPORT_NAME vision)
  target_link_libraries(pnmpc_vision INTERFACE pnmpc_core opencv_core opencv_imgproc
                                               opencv_calib3d opencv_aruco)
  target_include_directories(pnmpc_vision SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
  list(APPEND PNMPC_EXPORTED_TARGETS pnmpc_vision)
endif()

install(TARGETS ${PNMPC_EXPORTED_TARGETS} EXPORT pnmpcTargets)
install(DIRECTORY include/pnmpc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT pnmpcTargets NAMESPACE pnmpc::
        DESTINATION ${CMAKE_INSTALL_DATADIR}/pnmpc/cmake)
configure_package_config_file(cmake/pnmpcConfig.cmake.in
  ${PROJECT_BINARY_DIR}/pnmpcConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_DATADIR}/pnmpc/cmake)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/pnmpcConfigVersion.cmake
  COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
install(FILES ${PROJECT_BINARY_DIR}/pnmpcConfig.cmake
              ${PROJECT_BINARY_DIR}/pnmpcConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_DATADIR}/pnmpc/cmake)

if(PNMPC_BUILD_TESTS OR PNMPC_BUILD_BENCHMARKS OR PNMPC_BUILD_EXAMPLES)
  include(pnmpcWarnings)
  include(pnmpcControllers)
endif()
if(PNMPC_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(PNMPC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PNMPC_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(PNMPC_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
