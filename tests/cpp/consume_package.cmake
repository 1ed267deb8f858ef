# cmake -P script behind the find_package_consumer test.
file(REMOVE_RECURSE ${PREFIX} ${BUILD})
foreach(step
    "${CMAKE_COMMAND};--install;${MPC3_BUILD_DIR};--prefix;${PREFIX}"
    "${CMAKE_COMMAND};-S;${SOURCE};-B;${BUILD};-G;${GENERATOR};-DCMAKE_PREFIX_PATH=${PREFIX}"
    "${CMAKE_COMMAND};--build;${BUILD}"
    "${BUILD}/docking_step")
  execute_process(COMMAND ${step} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${step}")
  endif()
endforeach()
