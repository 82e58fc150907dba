pnmpc_add_test(test_perception_geometry SOURCES test_camera.cpp test_perception_jacobians.cpp
               ${PNMPC_ALLOC_COUNTER})
pnmpc_add_test(test_marker_covariance SOURCES test_marker_covariance.cpp)
pnmpc_add_test(test_feature_ekf SOURCES test_feature_ekf.cpp ${PNMPC_ALLOC_COUNTER})
