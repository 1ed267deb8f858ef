# C++ tests: one program each, printf output ending in "N passed, N failed", exit code 0 on success.
set(MPC3_CPP_TESTS test_chebyshev test_active_set test_controller test_discrete test_scale_factor
                   test_keepout test_sample_period test_moving_obstacle test_robustness
                   test_set_limits)
foreach(t IN LISTS MPC3_CPP_TESTS)
  add_executable(${t} ${t}.cpp)
  target_link_libraries(${t} PRIVATE mpc3::mpc3)
  target_compile_options(${t} PRIVATE -fno-exceptions -fno-rtti ${MPC3_WARNINGS} -Wno-conversion)
  add_test(NAME ${t} COMMAND ${t})
endforeach()
# The longest first (a fresh build has no CTest timing history to order by): with -j2 the two
# cores then finish together.
set_tests_properties(test_keepout test_robustness PROPERTIES COST 100)

# libccd (Debian libccd-dev, pkg-config "ccd") is the independent oracle of the scale factor: it
# is linked into this one test, never into the core or the C API.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CCD REQUIRED IMPORTED_TARGET ccd)
add_executable(test_scale_factor_ccd test_scale_factor_ccd.cpp)
target_link_libraries(test_scale_factor_ccd PRIVATE mpc3::mpc3 PkgConfig::CCD)
target_compile_options(test_scale_factor_ccd PRIVATE -fno-exceptions -fno-rtti ${MPC3_WARNINGS}
                                                     -Wno-conversion)
add_test(NAME test_scale_factor_ccd COMMAND test_scale_factor_ccd)

# The installed CMake package works for a downstream project: install into a scratch prefix, then
# configure, build and run examples/cpp against it with find_package(mpc3 CONFIG).
set(consumer_prefix ${CMAKE_BINARY_DIR}/consumer-prefix)
set(consumer_build ${CMAKE_BINARY_DIR}/consumer-build)
add_test(NAME find_package_consumer
  COMMAND ${CMAKE_COMMAND}
    -DMPC3_BUILD_DIR=${CMAKE_BINARY_DIR} -DPREFIX=${consumer_prefix} -DBUILD=${consumer_build}
    -DSOURCE=${PROJECT_SOURCE_DIR}/examples/cpp -DGENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consume_package.cmake)
