# Instruction-count benchmark on the emulated Cortex-M7 (bench/m7/README.md). Cross builds only,
# added by the top-level CMakeLists.txt when MPC3_BUILD_M7_BENCH is ON. One image per configuration:
#   m7_bench_baseline_q<Q>                       the loop without a controller (RAM baseline)
#   m7_bench_ctl_<N>_<Q>_<double|float>          mpc3::Controller<N, Q, Scalar>
#   m7_bench_dmpc_<P>_<Q>_<double|float>         mpc3::DiscreteMpc<P, Q, Scalar>
#   m7_bench_ko_<N>_3_<double|float>             Controller<N, 3, Scalar, N+1> with keep-out
#   m7_bench_ctl_<N>_<Q>_<scalar>_h<p>           the same with a horizon of p control periods
#   m7_bench_ctl_<N>_<Q>_<scalar>_same           Controller<N, Q, Scalar, 0, true>: identical axes
#   m7_bench_osqp_<P>_3                          OSQP's generated C, sparse discrete MPC, P samples
#   m7_bench_tiny_<P>_3                          TinyMPC's generated C++, P + 1 knot points
# Lists of "N:Q:scalar[:p|:same]" and "P:Q:scalar" choose the configurations (default: N = 3..8,
# Q = 1..6 in double and float, horizon 20 periods = 10 s, <3,3> at 10 and 40 periods, <3,3> and
# <8,6> with identical axes; P = 5..80 for
# Q = 3 and P = 5..40 for Q = 6 in double, P = 5..40 for Q = 3 in float; the discrete MPC's
# horizon is P control periods). The peers' images come from MPC3_M7_BENCH_PEERS_DIR, filled by
# bench/setup_peers.py at benchmark time (bench/m7/run.sh).
set(MPC3_M7_BENCH_CONTROLLERS "3:1:double;3:2:double;3:3:double;3:4:double;3:5:double;3:6:double;4:1:double;4:2:double;4:3:double;4:4:double;4:5:double;4:6:double;5:1:double;5:2:double;5:3:double;5:4:double;5:5:double;5:6:double;6:1:double;6:2:double;6:3:double;6:4:double;6:5:double;6:6:double;7:1:double;7:2:double;7:3:double;7:4:double;7:5:double;7:6:double;8:1:double;8:2:double;8:3:double;8:4:double;8:5:double;8:6:double;3:1:float;3:2:float;3:3:float;3:4:float;3:5:float;3:6:float;4:1:float;4:2:float;4:3:float;4:4:float;4:5:float;4:6:float;5:1:float;5:2:float;5:3:float;5:4:float;5:5:float;5:6:float;6:1:float;6:2:float;6:3:float;6:4:float;6:5:float;6:6:float;7:1:float;7:2:float;7:3:float;7:4:float;7:5:float;7:6:float;8:1:float;8:2:float;8:3:float;8:4:float;8:5:float;8:6:float;3:3:double:10;3:3:double:40;3:3:double:same;3:3:float:same;8:6:double:same" CACHE STRING
    "Controller<N,Q,Scalar> images of the M7 benchmark, as N:Q:scalar")
set(MPC3_M7_BENCH_DISCRETE "5:3:double;10:3:double;20:3:double;40:3:double;60:3:double;80:3:double;5:6:double;10:6:double;20:6:double;40:6:double;5:3:float;10:3:float;20:3:float;40:3:float" CACHE STRING
    "DiscreteMpc<P,Q,Scalar> images of the M7 benchmark, as P:Q:scalar")
set(MPC3_M7_BENCH_KEEPOUT "3:double;3:float;5:double;5:float;8:double;8:float" CACHE STRING
    "Controller<N,3,Scalar,N+1> images with keep-out of the M7 benchmark, as N:scalar")
set(MPC3_M7_BENCH_STEPS 400 CACHE STRING "Closed-loop steps per pass of the M7 benchmark")
set(MPC3_M7_BENCH_PEERS_DIR "" CACHE PATH "Output directory of bench/setup_peers.py (empty: no peer images)")
set(MPC3_M7_BENCH_SIZE_ONLY "320;640" CACHE STRING
    "P of TinyMPC images that run 4 steps only: their RAM, not their time (a step at P = 320 is ~2e8 instructions)")

set(bench_images "")
function(mpc3_m7_bench name)
  mpc3_qemu_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/bench_m7.cpp)
  target_compile_definitions(${name} PRIVATE ${ARGN} MPC3_BENCH_STEPS=${MPC3_M7_BENCH_STEPS})
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  set(bench_images ${bench_images} ${name} PARENT_SCOPE)
endfunction()

set(bench_qs "")
foreach(c IN LISTS MPC3_M7_BENCH_CONTROLLERS)
  string(REPLACE ":" ";" f "${c}")
  list(GET f 0 n)
  list(GET f 1 q)
  list(GET f 2 s)
  list(LENGTH f nf)
  set(opt "")
  if(nf GREATER 3)
    list(GET f 3 opt)
  endif()
  if(opt STREQUAL "same")
    mpc3_m7_bench(m7_bench_ctl_${n}_${q}_${s}_same MPC3_BENCH_KIND=1 MPC3_BENCH_N=${n} MPC3_BENCH_Q=${q}
                  MPC3_BENCH_SCALAR=${s} MPC3_BENCH_IDENTICAL=1)
  elseif(opt)
    mpc3_m7_bench(m7_bench_ctl_${n}_${q}_${s}_h${opt} MPC3_BENCH_KIND=1 MPC3_BENCH_N=${n} MPC3_BENCH_Q=${q}
                  MPC3_BENCH_SCALAR=${s} MPC3_BENCH_HORIZON_P=${opt})
  else()
    mpc3_m7_bench(m7_bench_ctl_${n}_${q}_${s} MPC3_BENCH_KIND=1 MPC3_BENCH_N=${n} MPC3_BENCH_Q=${q}
                  MPC3_BENCH_SCALAR=${s})
  endif()
  list(APPEND bench_qs "${q}:${s}")
endforeach()
foreach(c IN LISTS MPC3_M7_BENCH_DISCRETE)
  string(REPLACE ":" ";" f "${c}")
  list(GET f 0 p)
  list(GET f 1 q)
  list(GET f 2 s)
  mpc3_m7_bench(m7_bench_dmpc_${p}_${q}_${s} MPC3_BENCH_KIND=2 MPC3_BENCH_P=${p} MPC3_BENCH_Q=${q}
                MPC3_BENCH_SCALAR=${s})
  list(APPEND bench_qs "${q}:${s}")
endforeach()
foreach(c IN LISTS MPC3_M7_BENCH_KEEPOUT)
  string(REPLACE ":" ";" f "${c}")
  list(GET f 0 n)
  list(GET f 1 s)
  mpc3_m7_bench(m7_bench_ko_${n}_3_${s} MPC3_BENCH_KIND=3 MPC3_BENCH_N=${n} MPC3_BENCH_Q=3
                MPC3_BENCH_SCALAR=${s})
  list(APPEND bench_qs "3:${s}")
endforeach()
# The peers' generated code (bench/setup_peers.py): OSQP's embedded C, heap-free (the malloc trap
# is linked as in every image), and TinyMPC's C++, which allocates: its images get
# heap_runtime.cpp (newlib malloc on the free RAM, every call counted) instead of the trap.
set(BENCH_OSQP_PROBLEMS "")
set(BENCH_TINYMPC_PROBLEMS "")
if(MPC3_M7_BENCH_PEERS_DIR)
  include("${MPC3_M7_BENCH_PEERS_DIR}/peers.cmake")
endif()
enable_language(C)
set(osqp_lib "")
foreach(entry IN LISTS BENCH_OSQP_PROBLEMS)
  string(REPLACE "|" ";" f "${entry}")
  list(GET f 0 name)
  list(GET f 1 kind)
  list(GET f 2 q)
  list(GET f 3 p)
  list(GET f 5 dir)
  if(NOT kind STREQUAL "sparse" OR NOT q EQUAL 3)
    continue()
  endif()
  if(NOT osqp_lib)
    file(GLOB osqp_sources "${dir}/src/*.c")
    add_library(m7_bench_osqp STATIC ${osqp_sources})
    target_include_directories(m7_bench_osqp PUBLIC "${dir}/inc/public" "${dir}/inc/private" "${dir}")
    target_compile_options(m7_bench_osqp PRIVATE -w)
    target_link_libraries(m7_bench_osqp PUBLIC m)
    set(osqp_lib m7_bench_osqp)
  endif()
  mpc3_m7_bench(m7_bench_osqp_${p}_3 MPC3_BENCH_KIND=4 MPC3_BENCH_P=${p} MPC3_BENCH_Q=3
                MPC3_BENCH_SCALAR=double MPC3_BENCH_OSQP_NAME=${name})
  target_sources(m7_bench_osqp_${p}_3 PRIVATE "${dir}/${name}_workspace.c")
  set_source_files_properties("${dir}/${name}_workspace.c" PROPERTIES COMPILE_OPTIONS -w)
  target_link_libraries(m7_bench_osqp_${p}_3 PRIVATE m7_bench_osqp)
  list(APPEND bench_qs "3:double")
endforeach()

if(BENCH_TINYMPC_PROBLEMS)
  # firmware/qemu's start-up, semihosting and printf, without its malloc trap.
  set(qemu_dir ${CMAKE_CURRENT_SOURCE_DIR}/../../firmware/qemu)
  add_library(m7_bench_heap_rt OBJECT ${qemu_dir}/startup.cpp ${qemu_dir}/semihosting.cpp ${qemu_dir}/printf.cpp
              ${CMAKE_CURRENT_SOURCE_DIR}/heap_runtime.cpp)
  separate_arguments(m7_cpu NATIVE_COMMAND "${MPC3_M7_CPU_FLAGS}")
  target_include_directories(m7_bench_heap_rt PUBLIC ${qemu_dir} ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(m7_bench_heap_rt PUBLIC ${m7_cpu} -fno-exceptions -fno-rtti)
  target_compile_options(m7_bench_heap_rt PRIVATE -fno-builtin-printf -fno-builtin-malloc)
  target_link_options(m7_bench_heap_rt INTERFACE ${m7_cpu} -nostartfiles -T${qemu_dir}/mps2_an500.ld
                      -Wl,--gc-sections -Wl,--no-warn-rwx-segments
                      -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=free)
endif()
foreach(entry IN LISTS BENCH_TINYMPC_PROBLEMS)
  string(REPLACE "|" ";" f "${entry}")
  list(GET f 0 name)
  list(GET f 1 q)
  list(GET f 2 p)
  list(GET f 3 dir)
  if(NOT q EQUAL 3)
    continue()
  endif()
  set(img m7_bench_tiny_${p}_3)
  add_executable(${img} ${CMAKE_CURRENT_SOURCE_DIR}/bench_m7.cpp "${dir}/src/tiny_data.cpp"
                 "${dir}/tinympc/admm.cpp" "${dir}/tinympc/tiny_api.cpp" "${dir}/tinympc/rho_benchmark.cpp")
  set_target_properties(${img} PROPERTIES SUFFIX .elf)
  target_link_libraries(${img} PRIVATE m7_bench_heap_rt mpc3::mpc3)
  # TinyMPC's sources against the same Eigen as mpc3 (not the copy they ship with)
  target_include_directories(${img} PRIVATE "${dir}" "${dir}/include/Eigen" "${dir}/tinympc")
  set(steps ${MPC3_M7_BENCH_STEPS})
  if(p IN_LIST MPC3_M7_BENCH_SIZE_ONLY)
    set(steps 4)
  endif()
  target_compile_definitions(${img} PRIVATE MPC3_BENCH_KIND=5 MPC3_BENCH_P=${p} MPC3_BENCH_Q=3
                             MPC3_BENCH_SCALAR=double MPC3_BENCH_STEPS=${steps})
  set_source_files_properties("${dir}/src/tiny_data.cpp" "${dir}/tinympc/admm.cpp" "${dir}/tinympc/tiny_api.cpp"
                              "${dir}/tinympc/rho_benchmark.cpp" PROPERTIES COMPILE_OPTIONS -w)
  target_link_options(${img} PRIVATE -Wl,-Map=$<TARGET_FILE_DIR:${img}>/${img}.map)
  set(bench_images ${bench_images} ${img})
  list(APPEND bench_qs "3:double")
endforeach()

# One baseline per axis count and scalar (the plant state and the PD law are Q-sized).
list(REMOVE_DUPLICATES bench_qs)
foreach(qs IN LISTS bench_qs)
  string(REPLACE ":" ";" f "${qs}")
  list(GET f 0 q)
  list(GET f 1 s)
  mpc3_m7_bench(m7_bench_baseline_${q}_${s} MPC3_BENCH_KIND=0 MPC3_BENCH_Q=${q} MPC3_BENCH_SCALAR=${s})
endforeach()

# The list of images for bench/m7/run.sh.
string(REPLACE ";" "\n" bench_list "${bench_images}")
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/images.txt CONTENT "${bench_list}\n")
