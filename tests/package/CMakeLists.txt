# Installs pnmpc into a temporary prefix and builds a consumer project against it with
# find_package(pnmpc).
add_test(NAME package.find_package_consumer
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer-test
    -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWITH_VISION=${PNMPC_WITH_VISION}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
set_tests_properties(package.find_package_consumer PROPERTIES TIMEOUT 600)
