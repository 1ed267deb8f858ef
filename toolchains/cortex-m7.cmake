# Cross build for the Arm Cortex-M7 (FPv5-D16: single and double precision) with Debian's
# arm-none-eabi GCC and newlib, bare metal. CTest runs the test images in QEMU's mps2-an500.
#
#   cmake -S . -B build/m7 -G Ninja -DCMAKE_TOOLCHAIN_FILE=toolchains/cortex-m7.cmake
#   cmake --build build/m7 -j2 && ctest --test-dir build/m7
#
# Debian packages: gcc-arm-none-eabi binutils-arm-none-eabi libnewlib-arm-none-eabi
# libstdc++-arm-none-eabi-newlib qemu-system-arm libeigen3-dev.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(MPC3_M7_TOOL_PREFIX arm-none-eabi- CACHE STRING "Prefix of the cross tools")
set(CMAKE_C_COMPILER ${MPC3_M7_TOOL_PREFIX}gcc)
set(CMAKE_CXX_COMPILER ${MPC3_M7_TOOL_PREFIX}g++)
set(CMAKE_ASM_COMPILER ${MPC3_M7_TOOL_PREFIX}gcc)
# No operating system to link a test program against during compiler checks.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(MPC3_M7_CPU_FLAGS "-mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb")
set(CMAKE_C_FLAGS_INIT "${MPC3_M7_CPU_FLAGS} -ffunction-sections -fdata-sections")
set(CMAKE_CXX_FLAGS_INIT
    "${MPC3_M7_CPU_FLAGS} -fno-exceptions -fno-rtti -ffunction-sections -fdata-sections")
set(CMAKE_ASM_FLAGS_INIT "${MPC3_M7_CPU_FLAGS}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${MPC3_M7_CPU_FLAGS}")

# Libraries and headers of the target only; programs (qemu, size) from the host.
set(CMAKE_FIND_ROOT_PATH /usr/lib/arm-none-eabi)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
# Eigen is header-only and the same for every target: use the host's package configuration
# (Debian libeigen3-dev; its include directory /usr/include/eigen3 holds nothing but Eigen).
# An explicit <Package>_DIR is not re-rooted by CMAKE_FIND_ROOT_PATH.
if(NOT DEFINED Eigen3_DIR AND EXISTS /usr/share/eigen3/cmake/Eigen3Config.cmake)
  set(Eigen3_DIR /usr/share/eigen3/cmake CACHE PATH "Eigen3's CMake package directory")
endif()

# CTest (and add_test with a target) run M7 images in QEMU: the image path is appended after
# -kernel. Semihosting carries the console (to QEMU's stderr) and the exit status
# (SYS_EXIT_EXTENDED). -serial/-monitor none: QEMU never touches the terminal (-nographic alone
# would put stdin in raw mode).
set(MPC3_QEMU qemu-system-arm CACHE STRING "QEMU for Arm system emulation")
set(CMAKE_CROSSCOMPILING_EMULATOR
    ${MPC3_QEMU} -machine mps2-an500 -cpu cortex-m7 -nographic -serial null -monitor none
    -semihosting-config enable=on,target=native -kernel)
