# The C++ core tests on the Cortex-M7, run by CTest in QEMU mps2-an500 (the cross-compiling
# emulator of toolchains/cortex-m7.cmake), each image linked with firmware/qemu's start-up and
# malloc trap. Built from the same sources as the host tests (tests/cpp), plus a single-precision
# test and images whose failure must reach CTest.
set(host_tests ${PROJECT_SOURCE_DIR}/tests/cpp)
set(MPC3_M7_TEST_TIMEOUT 900 CACHE STRING "Timeout of one M7 test in QEMU [s]")
option(MPC3_M7_DEMO_FAILURE "Also register a failing M7 test without WILL_FAIL (CTest goes red)" OFF)

function(mpc3_m7_test name)
  cmake_parse_arguments(arg "" "" "SOURCES;DEFINITIONS" ${ARGN})
  mpc3_qemu_executable(${name} ${arg_SOURCES})
  target_include_directories(${name} PRIVATE ${host_tests})
  target_compile_definitions(${name} PRIVATE ${arg_DEFINITIONS})
  target_compile_options(${name} PRIVATE ${MPC3_WARNINGS} -Wno-conversion)
endfunction()

# The host's C++ tests, same sources (double; test_controller also runs Controller<3,3,float>).
foreach(t test_chebyshev test_active_set test_controller test_discrete test_keepout test_sample_period
          test_moving_obstacle test_robustness test_set_limits)
  mpc3_m7_test(m7_${t} SOURCES ${host_tests}/${t}.cpp)
  add_test(NAME m7_${t} COMMAND m7_${t})
  set_tests_properties(m7_${t} PROPERTIES TIMEOUT ${MPC3_M7_TEST_TIMEOUT}
                       FAIL_REGULAR_EXPRESSION "malloc trap|\\[m7\\] (exception|abort|assert)")
endforeach()
# The longest first (43 s and 28 s of 90 s in QEMU here): with -j2 the cores finish together.
set_tests_properties(m7_test_robustness m7_test_keepout PROPERTIES COST 100)

# Single precision: the dense QP, the controller and the discrete baseline in float against double.
mpc3_m7_test(m7_test_float SOURCES test_float.cpp)
add_test(NAME m7_test_float COMMAND m7_test_float)
set_tests_properties(m7_test_float PROPERTIES TIMEOUT ${MPC3_M7_TEST_TIMEOUT}
                     FAIL_REGULAR_EXPRESSION "malloc trap|\\[m7\\] (exception|abort|assert)")

# Failure paths. m7_fails_check is a plain CTest test marked WILL_FAIL: a failing CHECK gives a
# non-zero exit status through QEMU. The expect_* tests also pin the exit status and the message
# of each trap (1 CHECK, 3 malloc trap, 4 fault).
set(kinds check malloc new fault)
set(codes 1 3 3 4)
set(messages "traps: 1 passed, 1 failed" "malloc trap: malloc\\(24\\)" "malloc trap: operator new\\[\\]\\(24\\)"
             "\\[m7\\] exception 6 at pc [0-9a-f]+ \\(lr [0-9a-f]+\\): CFSR 00010000")
string(REPLACE ";" "|" emulator "${CMAKE_CROSSCOMPILING_EMULATOR}")
foreach(i RANGE 3)
  list(GET kinds ${i} kind)
  list(GET codes ${i} code)
  list(GET messages ${i} message)
  math(EXPR k "${i} + 1")
  mpc3_m7_test(m7_fails_${kind} SOURCES traps.cpp DEFINITIONS MPC3_TRAP_KIND=${k})
  add_test(NAME m7_expect_${kind}
           COMMAND ${CMAKE_COMMAND} -DEMULATOR=${emulator} -DIMAGE=$<TARGET_FILE:m7_fails_${kind}>
                   -DEXIT=${code} -DEXPECT=${message} -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
endforeach()
add_test(NAME m7_fails_check COMMAND m7_fails_check)
set_tests_properties(m7_fails_check PROPERTIES WILL_FAIL TRUE)
if(MPC3_M7_DEMO_FAILURE)
  add_test(NAME m7_demo_failure COMMAND m7_fails_check)
endif()

# Instruction-count guards: Controller<3,3> and Controller<8,6> double on bench/m7's closed loop
# (400 steps, horizon 10 s, control period 0.5 s), exact guest instructions under -icount and the
# controller's sizeof, against the committed baselines (instruction_baseline*.txt; +10 % fails).
# Update a baseline with the figures its test prints after a change that is meant to cost more, or
# after an improvement. <8,6> has its own: its worst step is the working set's O(m^2) work at
# m = 54, which <3,3> (m <= 13) barely shows, and GCC's inlining has moved it by 4 % unnoticed.
function(mpc3_m7_guard test n q baseline)
  set(image m7_guard_ctl_${n}_${q})
  mpc3_qemu_executable(${image} ${PROJECT_SOURCE_DIR}/bench/m7/bench_m7.cpp)
  target_compile_definitions(${image} PRIVATE MPC3_BENCH_KIND=1 MPC3_BENCH_N=${n} MPC3_BENCH_Q=${q}
                             MPC3_BENCH_SCALAR=double MPC3_BENCH_STEPS=400)
  # -g (the same code) for bench/m7/profile.py: instructions per function
  target_compile_options(${image} PRIVATE -g)
  add_test(NAME ${test}
           COMMAND ${CMAKE_COMMAND} -DEMULATOR=${emulator} -DIMAGE=$<TARGET_FILE:${image}>
                   -DBASELINE=${CMAKE_CURRENT_SOURCE_DIR}/${baseline}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/instruction_guard.cmake)
  set_tests_properties(${test} PROPERTIES TIMEOUT ${MPC3_M7_TEST_TIMEOUT})
endfunction()
mpc3_m7_guard(m7_instruction_guard 3 3 instruction_baseline.txt)
mpc3_m7_guard(m7_instruction_guard_8_6 8 6 instruction_baseline_8_6.txt)
