# libFuzzer targets (docs/robustness.md): Debian's clang with -fsanitize=fuzzer,address,undefined.
# Configured from the top level with -DMPC3_BUILD_FUZZERS=ON and CMAKE_CXX_COMPILER=clang++ (see
# the Makefile's fuzz and fuzz-smoke targets). Each target's seed corpus is fuzz/corpus/<name>/.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzzers need clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

set(coverage_ignore -fsanitize-coverage-ignorelist=${CMAKE_CURRENT_SOURCE_DIR}/coverage_ignore.txt)
set(MPC3_FUZZ_FLAGS -g -O2 -fno-omit-frame-pointer -fsanitize=fuzzer,address,undefined
                    -fno-sanitize-recover=all ${coverage_ignore})
set(MPC3_FUZZ_COMPILE_ONLY -g -O2 -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined
                           -fno-sanitize-recover=all ${coverage_ignore})

function(mpc3_fuzzer name)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_link_libraries(${name} PRIVATE mpc3)
  target_compile_options(${name} PRIVATE ${MPC3_FUZZ_FLAGS} ${MPC3_WARNINGS} -Wno-conversion)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endfunction()

mpc3_fuzzer(fuzz_dense_qp)
mpc3_fuzzer(fuzz_controller)
mpc3_fuzzer(fuzz_scale_factor)

# The C API with two controller sizes and one discrete size of its own (the library's size grid
# would take minutes to build with sanitizers), instrumented like the harness.
set(fuzz_sizes "MPC3_CONTROLLER_SIZE(3, 3)\nMPC3_CONTROLLER_SIZE(3, 1)\nMPC3_DISCRETE_SIZE(5, 1)\n")
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/mpc3_sizes.inc CONTENT "${fuzz_sizes}")
set(capi_sources ${PROJECT_SOURCE_DIR}/src/mpc3_c.cpp ${PROJECT_SOURCE_DIR}/src/scale_factor_c.cpp)
mpc3_size_unit(fuzz_sizes "${fuzz_sizes}")
add_library(fuzz_capi_lib STATIC ${capi_sources} $<TARGET_OBJECTS:fuzz_sizes>)
target_link_libraries(fuzz_capi_lib PRIVATE mpc3)
target_include_directories(fuzz_capi_lib PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_BINARY_DIR}/generated)
foreach(t fuzz_sizes fuzz_capi_lib)
  target_compile_options(${t} PRIVATE ${MPC3_FUZZ_COMPILE_ONLY} -fno-exceptions -fno-rtti ${MPC3_WARNINGS})
endforeach()
mpc3_fuzzer(fuzz_capi)
target_include_directories(fuzz_capi PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(fuzz_capi PRIVATE fuzz_capi_lib)
