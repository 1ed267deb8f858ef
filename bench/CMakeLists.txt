# Host benchmarks (added by the top-level CMakeLists.txt when MPC3_BUILD_BENCHMARKS is ON).
#
#   bench_host     mpc3 against the peers, native, interleaved (bench/README.md). The peers come
#                  from BENCH_PEERS_DIR, which bench/setup_peers.py fills at benchmark time from
#                  PyPI (DAQP's sdist, OSQP's and TinyMPC's generated code); nothing of theirs is
#                  in this repository. Without it bench_host runs mpc3 alone and says so.
#   bench_keepout  the scale-factor LP against libccd, and a step with keep-out rows.

set(BENCH_PEERS_DIR "" CACHE PATH "Output directory of bench/setup_peers.py (empty: no peers)")
option(MPC3_BENCH_NATIVE "Compile the benchmarks and the peers with -march=native" OFF)

set(BENCH_DAQP_DIR "")
set(BENCH_OSQP_PROBLEMS "")
set(BENCH_TINYMPC_PROBLEMS "")
set(BENCH_DAQP_VERSION "")
set(BENCH_OSQP_VERSION "")
set(BENCH_TINYMPC_VERSION "")
if(BENCH_PEERS_DIR)
  if(NOT EXISTS "${BENCH_PEERS_DIR}/peers.cmake")
    message(FATAL_ERROR "BENCH_PEERS_DIR=${BENCH_PEERS_DIR} has no peers.cmake (run bench/setup_peers.py)")
  endif()
  include("${BENCH_PEERS_DIR}/peers.cmake")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${BENCH_PEERS_DIR}/peers.cmake")
endif()

string(TOUPPER "${CMAKE_BUILD_TYPE}" bench_build_type)
set(bench_cxx_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${bench_build_type}} -std=c++17")
set(bench_native "")
if(MPC3_BENCH_NATIVE)
  set(bench_native -march=native)
  string(APPEND bench_cxx_flags " -march=native")
endif()

# Large DiscreteMpc<P, Q> sizes exceed Eigen's fixed-size (stack) limit of 128 KiB: the benchmark
# puts them on the heap and lifts the limit (the finding is reported in bench/README.md).
# The sweep points (q:p), each its own translation unit: the paper's Fig. 4, q = 1..6 at p = 5 and
# p = 5..200 at q = 3 and q = 6.
set(BENCH_HOST_POINTS "1:5;2:5;3:5;4:5;5:5;6:5;3:10;3:20;3:40;3:100;3:200;6:10;6:20;6:40;6:100;6:200"
    CACHE STRING "Sweep points q:p of bench_host")
add_executable(bench_host bench_host.cpp)
set(bench_points "")
foreach(pt IN LISTS BENCH_HOST_POINTS)
  string(REPLACE ":" ";" f "${pt}")
  list(GET f 0 q)
  list(GET f 1 p)
  add_library(bench_host_point_${q}_${p} OBJECT bench_host_point.cpp)
  target_compile_definitions(bench_host_point_${q}_${p} PRIVATE BENCH_Q=${q} BENCH_P=${p})
  target_sources(bench_host PRIVATE $<TARGET_OBJECTS:bench_host_point_${q}_${p}>)
  list(APPEND bench_host_targets bench_host_point_${q}_${p})
  string(APPEND bench_points " X(${q}, ${p})")
endforeach()
# mpc3's controllers, one translation unit per q of the points.
set(bench_qs "")
foreach(pt IN LISTS BENCH_HOST_POINTS)
  string(REPLACE ":" ";" f "${pt}")
  list(GET f 0 q)
  list(APPEND bench_qs ${q})
endforeach()
list(REMOVE_DUPLICATES bench_qs)
set(bench_qs_x "")
foreach(q IN LISTS bench_qs)
  add_library(bench_host_q_${q} OBJECT bench_host_q.cpp)
  target_compile_definitions(bench_host_q_${q} PRIVATE BENCH_Q=${q})
  target_sources(bench_host PRIVATE $<TARGET_OBJECTS:bench_host_q_${q}>)
  list(APPEND bench_host_targets bench_host_q_${q})
  string(APPEND bench_qs_x " X(${q})")
endforeach()
list(APPEND bench_host_targets bench_host)
foreach(t IN LISTS bench_host_targets)
  target_link_libraries(${t} PRIVATE mpc3::mpc3)
  target_compile_definitions(${t} PRIVATE EIGEN_STACK_ALLOCATION_LIMIT=0)
  target_compile_options(${t} PRIVATE ${bench_native})
  target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
endforeach()
set(have_daqp 0)
set(have_osqp 0)
set(have_tiny 0)
set(osqp_list "")
enable_language(C)
find_library(bench_libm m)

# DAQP: its C sources from the sdist, its own default math flags (FASTER_MATH), without PROFILING.
if(BENCH_DAQP_DIR AND EXISTS "${BENCH_DAQP_DIR}/src/daqp.c")
  file(GLOB bench_daqp_sources CONFIGURE_DEPENDS "${BENCH_DAQP_DIR}/src/*.c")
  add_library(bench_daqp STATIC ${bench_daqp_sources})
  target_include_directories(bench_daqp PUBLIC "${BENCH_DAQP_DIR}/include")
  target_compile_options(bench_daqp PRIVATE -fassociative-math -fno-signed-zeros -fno-trapping-math -w ${bench_native})
  if(bench_libm)
    target_link_libraries(bench_daqp PUBLIC ${bench_libm})
  endif()
  foreach(t IN LISTS bench_host_targets)
    target_link_libraries(${t} PRIVATE bench_daqp)
  endforeach()
  set(have_daqp 1)
endif()

# OSQP: the embedded solver sources once (identical in every generated folder), one workspace
# library per problem (its static data: `size` on it is OSQP's RAM).
set(osqp_first "")
foreach(entry IN LISTS BENCH_OSQP_PROBLEMS)
  string(REPLACE "|" ";" f "${entry}")
  list(GET f 0 name)
  list(GET f 1 kind)
  list(GET f 2 q)
  list(GET f 3 p)
  list(GET f 4 n)
  list(GET f 5 dir)
  if(NOT osqp_first)
    set(osqp_first "${dir}")
    file(GLOB bench_osqp_sources "${dir}/src/*.c")
    add_library(bench_osqp STATIC ${bench_osqp_sources})
    target_include_directories(bench_osqp PUBLIC "${dir}/inc/public" "${dir}/inc/private" "${dir}")
    target_compile_options(bench_osqp PRIVATE -w ${bench_native})
    if(bench_libm)
      target_link_libraries(bench_osqp PUBLIC ${bench_libm})
    endif()
  endif()
  add_library(bench_osqp_ws_${name} STATIC "${dir}/${name}_workspace.c")
  target_link_libraries(bench_osqp_ws_${name} PRIVATE bench_osqp)
  target_compile_options(bench_osqp_ws_${name} PRIVATE -w)
  target_link_libraries(bench_host PRIVATE bench_osqp_ws_${name})
  if(kind STREQUAL "sparse")
    set(k 0)
  else()
    set(k 1)
  endif()
  string(APPEND osqp_list " X(${name}, ${k}, ${q}, ${p}, ${n})")
  set(have_osqp 1)
endforeach()
if(have_osqp)
  foreach(t IN LISTS bench_host_targets)
    target_link_libraries(${t} PRIVATE bench_osqp)
  endforeach()
endif()

# TinyMPC: one generated problem per build (its generated data is one global, tiny_solver),
# compiled against the same Eigen as mpc3 (not the copy it ships), without its per-solve print.
set(tiny_q 0)
set(tiny_p 0)
if(BENCH_TINYMPC_PROBLEMS)
  list(GET BENCH_TINYMPC_PROBLEMS 0 entry)
  string(REPLACE "|" ";" f "${entry}")
  list(GET f 1 tiny_q)
  list(GET f 2 tiny_p)
  list(GET f 3 dir)
  add_library(bench_tinympc STATIC "${dir}/src/tiny_data.cpp" "${dir}/tinympc/admm.cpp" "${dir}/tinympc/tiny_api.cpp"
              "${dir}/tinympc/rho_benchmark.cpp")
  target_link_libraries(bench_tinympc PUBLIC Eigen3::Eigen)
  target_include_directories(bench_tinympc PUBLIC "${dir}" "${dir}/include/Eigen" "${dir}/tinympc")
  target_compile_options(bench_tinympc PRIVATE -w ${bench_native})
  foreach(t IN LISTS bench_host_targets)
    target_link_libraries(${t} PRIVATE bench_tinympc)
  endforeach()
  set(have_tiny 1)
endif()

file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/bench_peers.h CONTENT
"#pragma once
// generated by bench/CMakeLists.txt from ${BENCH_PEERS_DIR}/peers.cmake
#define BENCH_HAVE_DAQP ${have_daqp}
#define BENCH_HAVE_OSQP ${have_osqp}
#define BENCH_HAVE_TINYMPC ${have_tiny}
#define BENCH_OSQP_PROBLEMS(X)${osqp_list}
#define BENCH_POINTS(X)${bench_points}
#define BENCH_QS(X)${bench_qs_x}
#define BENCH_TINY_Q ${tiny_q}
#define BENCH_TINY_P ${tiny_p}
#define BENCH_DAQP_VERSION \"${BENCH_DAQP_VERSION}\"
#define BENCH_OSQP_VERSION \"${BENCH_OSQP_VERSION}\"
#define BENCH_TINYMPC_VERSION \"${BENCH_TINYMPC_VERSION}\"
#define BENCH_CXX_FLAGS \"${bench_cxx_flags}\"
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
  target_compile_options(bench_keepout PRIVATE ${bench_native})
else()
  message(STATUS "bench: libccd not found (pkg-config ccd): bench_keepout not built")
endif()
