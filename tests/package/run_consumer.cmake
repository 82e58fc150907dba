# cmake -P script: configure + install pnmpc (headers only, no tests) into WORK_DIR/prefix, then
# configure, build and run the consumer project against that prefix.
file(REMOVE_RECURSE ${WORK_DIR})
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "command failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
endfunction()
run(${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${WORK_DIR}/pnmpc-build -DPNMPC_BUILD_TESTS=OFF
    -DPNMPC_BUILD_BENCHMARKS=OFF -DPNMPC_BUILD_EXAMPLES=OFF -DPNMPC_WITH_VISION=${WITH_VISION}
    -DCMAKE_INSTALL_PREFIX=${WORK_DIR}/prefix)
run(${CMAKE_COMMAND} --install ${WORK_DIR}/pnmpc-build)
if(NOT EXISTS ${WORK_DIR}/prefix/share/pnmpc/cmake/pnmpcConfigVersion.cmake)
  message(FATAL_ERROR "pnmpcConfigVersion.cmake was not installed")
endif()
run(${CMAKE_COMMAND} -S ${CONSUMER_DIR} -B ${WORK_DIR}/consumer-build
    -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_BUILD_TYPE=Release)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/consumer-build)
run(${WORK_DIR}/consumer-build/consumer)
message(STATUS "consumer built and ran against the installed pnmpc")
