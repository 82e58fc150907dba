set(_pnmpc_vision_tests test_vision_detection test_covariance_monte_carlo)
pnmpc_add_test(test_vision_detection SOURCES test_vision_detection.cpp LIBS pnmpc::vision)
pnmpc_add_test(test_covariance_monte_carlo SOURCES test_covariance_monte_carlo.cpp
               LIBS pnmpc::vision)

# GCC 12 false positives inside its AVX-512 intrinsics with -march=native (GCC bug 105593);
# same flags as the pending change to cmake/pnmpcWarnings.cmake.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  foreach(t ${_pnmpc_vision_tests})
    target_compile_options(${t} PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized
                           -Wno-array-bounds -Wno-stringop-overread -Wno-stringop-overflow)
  endforeach()
endif()
