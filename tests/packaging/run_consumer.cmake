# cmake -DSOURCE=<consumer> -DBINARY=<dir> -DGENERATOR=<gen> "-DARGS=<a;b>" -P run_consumer.cmake
# Configures, builds and runs the consumer in a fresh directory.
file(REMOVE_RECURSE "${BINARY}")
execute_process(COMMAND "${CMAKE_COMMAND}" -S "${SOURCE}" -B "${BINARY}" -G "${GENERATOR}" ${ARGS}
                RESULT_VARIABLE result)
if(result)
  message(FATAL_ERROR "configuring the consumer failed")
endif()
execute_process(COMMAND "${CMAKE_COMMAND}" --build "${BINARY}" RESULT_VARIABLE result)
if(result)
  message(FATAL_ERROR "building the consumer failed")
endif()
execute_process(COMMAND "${BINARY}/consumer" RESULT_VARIABLE result)
if(result)
  message(FATAL_ERROR "the consumer ran but failed")
endif()
