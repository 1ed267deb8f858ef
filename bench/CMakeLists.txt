# Benchmarks (added by the top-level CMakeLists.txt when MPC3_BUILD_BENCHMARKS is ON).
#
#   bench_keepout: see below.
#   bench_step: mpc3::Controller step time (warm, cold) in a closed loop, side by side with DAQP
#               on the same QP. DAQP is compiled in only when DAQP_SOURCE_DIR points at a DAQP
#               checkout OUTSIDE this repository (bench/run.sh makes one in /tmp); DAQP code is
#               never copied into the repository.

set(DAQP_SOURCE_DIR "" CACHE PATH
    "A DAQP source checkout (github.com/darnstrom/daqp) for the peer benchmark; empty: peer disabled")
option(MPC3_BENCH_NATIVE "Compile the benchmarks (and DAQP) with -march=native" OFF)

add_executable(bench_step bench_step.cpp)
target_link_libraries(bench_step PRIVATE mpc3::mpc3)
target_include_directories(bench_step PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
if(MPC3_BENCH_NATIVE)
  target_compile_options(bench_step PRIVATE -march=native)
endif()

string(TOUPPER "${CMAKE_BUILD_TYPE}" bench_build_type)
set(bench_cxx_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${bench_build_type}} -std=c++17")
if(MPC3_BENCH_NATIVE)
  string(APPEND bench_cxx_flags " -march=native")
endif()
string(STRIP "${bench_cxx_flags}" bench_cxx_flags)
set(bench_c_flags "")
set(bench_daqp_commit "unknown")

if(DAQP_SOURCE_DIR)
  if(NOT EXISTS "${DAQP_SOURCE_DIR}/src/daqp.c" OR NOT EXISTS "${DAQP_SOURCE_DIR}/include/api.h")
    message(FATAL_ERROR "DAQP_SOURCE_DIR=${DAQP_SOURCE_DIR} does not hold DAQP's src/ and include/")
  endif()
  enable_language(C)
  file(GLOB bench_daqp_sources CONFIGURE_DEPENDS "${DAQP_SOURCE_DIR}/src/*.c")
  add_library(mpc3_bench_daqp STATIC ${bench_daqp_sources})
  target_include_directories(mpc3_bench_daqp PUBLIC "${DAQP_SOURCE_DIR}/include")
  # DAQP's own build defaults: FASTER_MATH ON. PROFILING (DAQP's internal clock_gettime around
  # each solve) is left off: we time from outside, and it would only add to DAQP's time.
  set(bench_daqp_options -fassociative-math -fno-signed-zeros -fno-trapping-math)
  if(MPC3_BENCH_NATIVE)
    list(APPEND bench_daqp_options -march=native)
  endif()
  target_compile_options(mpc3_bench_daqp PRIVATE ${bench_daqp_options} -w)
  find_library(bench_libm m)
  if(bench_libm)
    target_link_libraries(mpc3_bench_daqp PUBLIC ${bench_libm})
  endif()
  target_link_libraries(bench_step PRIVATE mpc3_bench_daqp)
  target_compile_definitions(bench_step PRIVATE MPC3_BENCH_DAQP=1)
  list(JOIN bench_daqp_options " " bench_daqp_options_str)
  set(bench_c_flags "${CMAKE_C_FLAGS} ${CMAKE_C_FLAGS_${bench_build_type}} ${bench_daqp_options_str}")
  string(STRIP "${bench_c_flags}" bench_c_flags)
  if(EXISTS "${DAQP_SOURCE_DIR}/DAQP_COMMIT")  # written by bench/run.sh at checkout
    file(STRINGS "${DAQP_SOURCE_DIR}/DAQP_COMMIT" bench_daqp_commit LIMIT_COUNT 1)
  endif()
  message(STATUS "bench: DAQP peer enabled from ${DAQP_SOURCE_DIR} (commit ${bench_daqp_commit})")
else()
  message(STATUS "bench: DAQP_SOURCE_DIR not set: bench_step runs without the DAQP peer")
endif()

file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/bench_config.h CONTENT
"#pragma once
#define MPC3_BENCH_CXX_COMPILER \"${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} (${CMAKE_CXX_COMPILER})\"
#define MPC3_BENCH_CXX_FLAGS \"${bench_cxx_flags}\"
#define MPC3_BENCH_C_FLAGS \"${bench_c_flags}\"
#define MPC3_BENCH_DAQP_DIR \"${DAQP_SOURCE_DIR}\"
#define MPC3_BENCH_DAQP_COMMIT \"${bench_daqp_commit}\"
")

# bench_keepout: the scale-factor solve against libccd's GJK/MPR (Debian libccd-dev, linked into
# this program only) and the controller step with keep-out rows active.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(BENCH_CCD IMPORTED_TARGET ccd)
endif()
if(BENCH_CCD_FOUND)
  add_executable(bench_keepout bench_keepout.cpp)
  target_link_libraries(bench_keepout PRIVATE mpc3::mpc3 PkgConfig::BENCH_CCD)
  if(MPC3_BENCH_NATIVE)
    target_compile_options(bench_keepout PRIVATE -march=native)
  endif()
else()
  message(STATUS "bench: libccd not found (pkg-config ccd): bench_keepout not built")
endif()
