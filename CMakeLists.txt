cmake_minimum_required(VERSION 3.20)
project(mpc3 VERSION 0.1.0 LANGUAGES CXX)

# One build for the host and (with toolchains/cortex-m7.cmake) the Cortex-M7.
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

string(COMPARE EQUAL "${CMAKE_SOURCE_DIR}" "${CMAKE_CURRENT_SOURCE_DIR}" MPC3_TOP_LEVEL)
option(MPC3_BUILD_C_API "Build the C API shared library (libmpc3_c)" ON)
option(MPC3_BUILD_TESTS "Build the C++ tests" ${MPC3_TOP_LEVEL})
option(MPC3_BUILD_BENCHMARKS "Build the benchmark programs" ${MPC3_TOP_LEVEL})
option(MPC3_BUILD_FUZZERS "Build the libFuzzer targets (clang; fuzz/)" OFF)
# Off by default: a pip user on another compiler (or a newer one, with new warnings) must still
# get a library. make test's C++ build turns it on, so our own compiler stays warning-free.
option(MPC3_WERROR "Warnings are errors (MPC3_WARNINGS) in the C API, the tests and the fuzzers" OFF)

# The sizes compiled into the C API: every order with every axis count, one translation unit per
# order (README, "Sizes"); MPC3_EXTRA_CONTROLLER_SIZES adds "n:q" pairs, e.g.
# "9:4;16:3". The default grid holds what the tests, the demo and the application use.
set(MPC3_CONTROLLER_ORDERS 3 4 5 6 7 8 10 12 CACHE STRING "Chebyshev orders n of the C API")
set(MPC3_CONTROLLER_AXES 1 2 3 6 CACHE STRING "Axis counts q of the C API")
set(MPC3_EXTRA_CONTROLLER_SIZES "" CACHE STRING "Extra n:q controller sizes of the C API")
set(MPC3_DISCRETE_SAMPLES 5 10 20 40 CACHE STRING "Samples P of the discrete baseline in the C API")
set(MPC3_DISCRETE_AXES 1 3 6 CACHE STRING "Axis counts q of the discrete baseline in the C API")

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# ---- the header-only core -------------------------------------------------------------------
add_library(mpc3 INTERFACE)
add_library(mpc3::mpc3 ALIAS mpc3)
target_include_directories(mpc3 INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(mpc3 INTERFACE Eigen3::Eigen)
target_compile_features(mpc3 INTERFACE cxx_std_17)

set(MPC3_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(MPC3_WERROR)
  list(APPEND MPC3_WARNINGS -Werror)
endif()

# ---- cross build for the Cortex-M7 (toolchains/cortex-m7.cmake) -----------------------------
# Only the header-only core, the QEMU emulator target (firmware/qemu) and the tests that run on it
# (tests/m7, through CTest's cross-compiling emulator); as a subproject, only the core. The C API
# shared library, the host tests, the benchmarks and the install rules below are host-only:
# return() skips them.
if(CMAKE_CROSSCOMPILING)
  if(MPC3_BUILD_TESTS)
    enable_testing()
    add_subdirectory(firmware/qemu)
    add_subdirectory(tests/m7)
  endif()
  # Instruction-count benchmark in QEMU (bench/m7, make bench-m7); off so that make test's M7
  # build does not grow.
  option(MPC3_BUILD_M7_BENCH "Build the Cortex-M7 instruction-count benchmark images (bench/m7)" OFF)
  if(MPC3_BUILD_M7_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/m7/CMakeLists.txt)
    if(NOT MPC3_BUILD_TESTS)
      add_subdirectory(firmware/qemu)
    endif()
    add_subdirectory(bench/m7)
  endif()
  # The Teensy 4.1 image and its static checks (firmware/teensy41, make firmware).
  option(MPC3_BUILD_TEENSY41 "Build the Teensy 4.1 image (firmware/teensy41)" ${MPC3_TOP_LEVEL})
  if(MPC3_BUILD_TEENSY41)
    enable_testing()
    add_subdirectory(firmware/teensy41)
  endif()
  return()
endif()
# ---- end of the cross build ------------------------------------------------------------------

# ---- the C API shared library ----------------------------------------------------------------
# mpc3_size_unit(<target> <list>): an object library compiling src/size_instances.cpp for the
# sizes in <list> (lines "MPC3_CONTROLLER_SIZE(n, q)" / "MPC3_DISCRETE_SIZE(p, q)"), written as
# unit_sizes.inc into the unit's own include directory. Used here and by fuzz/.
function(mpc3_size_unit target sizes)
  set(dir ${CMAKE_CURRENT_BINARY_DIR}/generated/${target})
  file(CONFIGURE OUTPUT ${dir}/unit_sizes.inc CONTENT "${sizes}")
  add_library(${target} OBJECT ${PROJECT_SOURCE_DIR}/src/size_instances.cpp)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/src ${dir})
  target_link_libraries(${target} PRIVATE mpc3)
endfunction()

if(MPC3_BUILD_C_API)
  # One unit per order n (per sample count p of the baseline) with all its axis counts.
  set(sizes_inc "")
  set(instance_objects "")
  set(controller_sizes "")
  foreach(n IN LISTS MPC3_CONTROLLER_ORDERS)
    foreach(q IN LISTS MPC3_CONTROLLER_AXES)
      list(APPEND controller_sizes "${n}:${q}")
    endforeach()
  endforeach()
  list(APPEND controller_sizes ${MPC3_EXTRA_CONTROLLER_SIZES})
  list(REMOVE_DUPLICATES controller_sizes)
  set(orders "")
  foreach(size IN LISTS controller_sizes)
    string(REPLACE ":" ";" nq "${size}")
    list(GET nq 0 n)
    list(GET nq 1 q)
    list(APPEND orders ${n})
    string(APPEND unit_${n} "MPC3_CONTROLLER_SIZE(${n}, ${q})\n")
  endforeach()
  list(REMOVE_DUPLICATES orders)
  foreach(n IN LISTS orders)
    mpc3_size_unit(mpc3_controller_${n} "${unit_${n}}")
    list(APPEND instance_objects mpc3_controller_${n})
    string(APPEND sizes_inc "${unit_${n}}")
  endforeach()
  foreach(p IN LISTS MPC3_DISCRETE_SAMPLES)
    set(unit "")
    foreach(q IN LISTS MPC3_DISCRETE_AXES)
      string(APPEND unit "MPC3_DISCRETE_SIZE(${p}, ${q})\n")
    endforeach()
    mpc3_size_unit(mpc3_discrete_${p} "${unit}")
    list(APPEND instance_objects mpc3_discrete_${p})
    string(APPEND sizes_inc "${unit}")
  endforeach()
  file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/mpc3_sizes.inc CONTENT "${sizes_inc}")

  add_library(mpc3_c SHARED src/mpc3_c.cpp src/scale_factor_c.cpp)
  foreach(obj IN LISTS instance_objects)
    target_compile_options(${obj} PRIVATE -fno-exceptions -fno-rtti ${MPC3_WARNINGS})
    set_target_properties(${obj} PROPERTIES POSITION_INDEPENDENT_CODE ON
                                            CXX_VISIBILITY_PRESET hidden)
    target_sources(mpc3_c PRIVATE $<TARGET_OBJECTS:${obj}>)
  endforeach()
  target_include_directories(mpc3_c PRIVATE src ${CMAKE_CURRENT_BINARY_DIR}/generated
                             PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src>)
  target_link_libraries(mpc3_c PRIVATE mpc3)
  target_compile_options(mpc3_c PRIVATE -fno-exceptions -fno-rtti ${MPC3_WARNINGS})
  set_target_properties(mpc3_c PROPERTIES CXX_VISIBILITY_PRESET hidden
                                          VISIBILITY_INLINES_HIDDEN ON)
endif()

# ---- static analysis (tools/lint.sh, make lint) ------------------------------------------------
# One translation unit with every public header and the float class templates, for clang-tidy's
# compile_commands.json only: never built by default.
option(MPC3_LINT_HEADERS "Add the header translation unit of tools/lint.sh (not built)" OFF)
if(MPC3_LINT_HEADERS)
  add_library(mpc3_lint_headers OBJECT EXCLUDE_FROM_ALL tools/lint/all_headers.cpp)
  target_link_libraries(mpc3_lint_headers PRIVATE mpc3)
  target_compile_options(mpc3_lint_headers PRIVATE -fno-exceptions -fno-rtti ${MPC3_WARNINGS})
endif()

# ---- tests, fuzzers and benchmarks ---------------------------------------------------------------
if(MPC3_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()
if(MPC3_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
if(MPC3_BUILD_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()

# ---- install ---------------------------------------------------------------------------------
if(DEFINED SKBUILD)
  # pip install .: the library and its header go next to the Python modules.
  install(TARGETS mpc3_c LIBRARY DESTINATION ${SKBUILD_PLATLIB_DIR}/mpc3_c)
  install(FILES src/mpc3.h DESTINATION ${SKBUILD_PLATLIB_DIR}/mpc3_c)
else()
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  install(DIRECTORY include/mpc3 DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(TARGETS mpc3 EXPORT mpc3Targets)
  if(MPC3_BUILD_C_API)
    install(TARGETS mpc3_c EXPORT mpc3Targets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
    install(FILES src/mpc3.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  endif()
  install(EXPORT mpc3Targets NAMESPACE mpc3:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mpc3)
  configure_package_config_file(cmake/mpc3Config.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/mpc3Config.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mpc3)
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/mpc3ConfigVersion.cmake
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/mpc3Config.cmake
                ${CMAKE_CURRENT_BINARY_DIR}/mpc3ConfigVersion.cmake
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mpc3)
endif()
