# The emulator target: QEMU mps2-an500 (Cortex-M7). Cross builds only (toolchains/cortex-m7.cmake).
#
#   mpc3_qemu                    object library: start-up, semihosting, printf, malloc trap, and
#                                (as usage requirements) the linker script and link options
#   mpc3_qemu_executable(name src...)   an emulator image <name> (ELF) linked with mpc3_qemu and
#                                mpc3::mpc3, with a map file and a size line after the link
add_library(mpc3_qemu OBJECT
  ${CMAKE_CURRENT_SOURCE_DIR}/startup.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/semihosting.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/printf.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/malloc_trap.cpp)
target_include_directories(mpc3_qemu PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# The CPU and ABI flags of the toolchain file, and no exceptions or RTTI, also as usage
# requirements: a CMAKE_CXX_FLAGS given on the command line replaces the toolchain's
# CMAKE_CXX_FLAGS_INIT, and must not give an image for the wrong ISA or float ABI, or one whose
# exception support pulls in libstdc++'s heap-allocating emergency pool.
if(NOT MPC3_M7_CPU_FLAGS)
  message(FATAL_ERROR "firmware/qemu needs toolchains/cortex-m7.cmake (MPC3_M7_CPU_FLAGS)")
endif()
separate_arguments(mpc3_m7_cpu NATIVE_COMMAND "${MPC3_M7_CPU_FLAGS}")
target_compile_options(mpc3_qemu PUBLIC ${mpc3_m7_cpu} -fno-exceptions -fno-rtti)
target_link_options(mpc3_qemu INTERFACE ${mpc3_m7_cpu})
target_compile_options(mpc3_qemu PRIVATE -Wall -Wextra -fno-builtin-printf -fno-builtin-malloc)
# Code built for this target may replace host-only heap instrumentation by the trap.
target_compile_definitions(mpc3_qemu PUBLIC MPC3_MALLOC_TRAP=1)
target_link_options(mpc3_qemu INTERFACE
  -nostartfiles
  -T${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld
  -Wl,--gc-sections
  -Wl,--no-warn-rwx-segments)
set_property(TARGET mpc3_qemu APPEND PROPERTY INTERFACE_LINK_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld)

find_program(MPC3_ARM_SIZE NAMES ${MPC3_M7_TOOL_PREFIX}size arm-none-eabi-size)

function(mpc3_qemu_executable name)
  add_executable(${name} ${ARGN})
  set_target_properties(${name} PROPERTIES SUFFIX .elf)
  target_link_libraries(${name} PRIVATE mpc3_qemu mpc3::mpc3)
  target_link_options(${name} PRIVATE -Wl,-Map=$<TARGET_FILE_DIR:${name}>/${name}.map)
  if(MPC3_ARM_SIZE)
    add_custom_command(TARGET ${name} POST_BUILD
      COMMAND ${MPC3_ARM_SIZE} $<TARGET_FILE:${name}> VERBATIM)
  endif()
endfunction()
