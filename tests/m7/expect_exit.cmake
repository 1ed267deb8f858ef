# Runs an emulator image and requires a given exit status and a line of its output:
#   cmake -DEMULATOR=<cmd|arg|...> -DIMAGE=<elf> -DEXIT=<code> -DEXPECT=<regex> -P expect_exit.cmake
# (EMULATOR's arguments are separated by '|' so that the list survives add_test.)
string(REPLACE "|" ";" emulator "${EMULATOR}")
execute_process(COMMAND ${emulator} ${IMAGE} RESULT_VARIABLE code OUTPUT_VARIABLE out
                ERROR_VARIABLE err TIMEOUT 120)
set(all "${out}${err}")
message("${all}")
if(NOT "${code}" STREQUAL "${EXIT}")
  message(FATAL_ERROR "exit status ${code}, expected ${EXIT}")
endif()
if(NOT all MATCHES "${EXPECT}")
  message(FATAL_ERROR "output does not match: ${EXPECT}")
endif()
message("exit status ${code} and output as expected")
