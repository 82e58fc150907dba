# Needs OpenCV (PNMPC_WITH_VISION).
if(NOT TARGET pnmpc::vision)
  return()
endif()

pnmpc_add_test(test_vision_detection SOURCES test_vision_detection.cpp LIBS pnmpc::vision)
pnmpc_add_test(test_covariance_monte_carlo SOURCES test_covariance_monte_carlo.cpp
               LIBS pnmpc::vision)
pnmpc_add_test(test_vision_pipeline SOURCES test_vision_pipeline.cpp LIBS pnmpc::vision)

