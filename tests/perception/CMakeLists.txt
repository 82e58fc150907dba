set(_pnmpc_perception_tests test_perception_geometry test_marker_covariance test_feature_ekf)
pnmpc_add_test(test_perception_geometry SOURCES test_camera.cpp test_perception_jacobians.cpp
               ${PNMPC_ALLOC_COUNTER})
pnmpc_add_test(test_marker_covariance SOURCES test_marker_covariance.cpp)
pnmpc_add_test(test_feature_ekf SOURCES test_feature_ekf.cpp ${PNMPC_ALLOC_COUNTER})

# GCC 12 reports (maybe-)uninitialized inside its own AVX-512 intrinsics when Eigen's packet
# kernels are inlined with -march=native (GCC bug 105593). Same flags as the pending change to
# cmake/pnmpcWarnings.cmake; harmless duplicates once that is merged.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  foreach(t ${_pnmpc_perception_tests})
    target_compile_options(${t} PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized
                           -Wno-array-bounds -Wno-stringop-overread -Wno-stringop-overflow)
  endforeach()
endif()
