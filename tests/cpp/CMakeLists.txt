# C++ tests: one program each, printf output ending in "N passed, N failed", exit code 0 on success.
set(MPC3_CPP_TESTS test_chebyshev test_active_set test_controller test_discrete)
foreach(t IN LISTS MPC3_CPP_TESTS)
  add_executable(${t} ${t}.cpp)
  target_link_libraries(${t} PRIVATE mpc3::mpc3)
  target_compile_options(${t} PRIVATE -fno-exceptions -fno-rtti ${MPC3_WARNINGS} -Wno-conversion)
  add_test(NAME ${t} COMMAND ${t})
endforeach()
