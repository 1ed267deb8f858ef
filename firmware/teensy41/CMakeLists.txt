# The Teensy 4.1 image (i.MX RT1062): mpc3::Controller<3,3,float> with keep-out in a closed loop on the board,
# with our own boot header, start-up and linker script. Cross builds only (toolchains/cortex-m7.cmake).
#
#   mpc3_teensy41        the ELF, then (after the link) mpc3_teensy41.hex and the size report,
#                        which fails the build when a budget below is exceeded
#   teensy41_* tests     static checks of the ELF and the .hex, their failure paths, and
#                        teensy_loader_cli's parse of the .hex (README.md)
if(NOT MPC3_M7_CPU_FLAGS)
  message(FATAL_ERROR "firmware/teensy41 needs toolchains/cortex-m7.cmake (MPC3_M7_CPU_FLAGS)")
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter)

# Budgets of the size report [bytes]. The regions themselves are enforced by the linker; these
# keep room to grow visible and fail the build before a region is full.
set(MPC3_TEENSY41_FLASH_BUDGET 262144 CACHE STRING "Teensy 4.1: flash image budget [bytes]")
set(MPC3_TEENSY41_ITCM_BUDGET 106496 CACHE STRING "Teensy 4.1: ITCM code budget [bytes] (region 128 KB; README.md)")
set(MPC3_TEENSY41_DTCM_BUDGET 65536 CACHE STRING "Teensy 4.1: DTCM static data budget (.data, .rodata, .bss) [bytes]")
set(MPC3_TEENSY41_OCRAM_BUDGET 524288 CACHE STRING "Teensy 4.1: OCRAM budget [bytes]")
set(MPC3_TEENSY41_STACK_RESERVE 32768 CACHE STRING "Teensy 4.1: DTCM kept free for the stack [bytes] (linker and size report)")

set(here ${CMAKE_CURRENT_SOURCE_DIR})
set(tools ${here}/tools)
add_executable(mpc3_teensy41
  ${here}/boot_header.cpp ${here}/startup.cpp ${here}/main.cpp ${here}/lpuart6.cpp
  ${here}/led.cpp ${here}/print.cpp ${here}/stack.cpp)
set_target_properties(mpc3_teensy41 PROPERTIES SUFFIX .elf)
target_link_libraries(mpc3_teensy41 PRIVATE mpc3::mpc3)
# The toolchain's CPU flags again (a CMAKE_CXX_FLAGS on the command line replaces them), no
# exceptions or RTTI, and no thread-safe statics (single core, no RTOS: no __cxa_guard_*).
separate_arguments(t41_cpu NATIVE_COMMAND "${MPC3_M7_CPU_FLAGS}")
target_compile_options(mpc3_teensy41 PRIVATE ${t41_cpu} -fno-exceptions -fno-rtti
                       -fno-threadsafe-statics ${MPC3_WARNINGS})
target_link_options(mpc3_teensy41 PRIVATE ${t41_cpu}
  -nostartfiles
  -T${here}/imxrt1062.ld
  -Wl,--defsym=__stack_reserve__=${MPC3_TEENSY41_STACK_RESERVE}
  -Wl,--gc-sections
  -Wl,--no-warn-rwx-segments
  -Wl,-Map=$<TARGET_FILE_DIR:mpc3_teensy41>/mpc3_teensy41.map)
set_property(TARGET mpc3_teensy41 APPEND PROPERTY LINK_DEPENDS ${here}/imxrt1062.ld)

set(t41_elf $<TARGET_FILE:mpc3_teensy41>)
set(t41_hex ${CMAKE_CURRENT_BINARY_DIR}/mpc3_teensy41.hex)
set(t41_budgets --flash-max ${MPC3_TEENSY41_FLASH_BUDGET} --itcm-max ${MPC3_TEENSY41_ITCM_BUDGET}
    --dtcm-max ${MPC3_TEENSY41_DTCM_BUDGET} --ocram-max ${MPC3_TEENSY41_OCRAM_BUDGET}
    --stack-min ${MPC3_TEENSY41_STACK_RESERVE})
add_custom_command(TARGET mpc3_teensy41 POST_BUILD
  COMMAND ${CMAKE_OBJCOPY} -O ihex ${t41_elf} ${t41_hex}
  COMMAND Python3::Interpreter -B ${tools}/size_report.py ${t41_elf} ${t41_budgets}
  BYPRODUCTS ${t41_hex}
  COMMENT "Teensy 4.1: mpc3_teensy41.hex and the size report"
  VERBATIM)
# The report again on demand (make firmware), also when nothing was relinked.
add_custom_target(mpc3_teensy41_size
  COMMAND Python3::Interpreter -B ${tools}/size_report.py ${t41_elf} ${t41_budgets}
  DEPENDS mpc3_teensy41
  VERBATIM)

# ---- static checks (quick: no emulator) -----------------------------------------------------
# Deliberately broken copies, for the tests that prove each check can fail.
set(bad ${CMAKE_CURRENT_BINARY_DIR}/bad)
set(bad_kinds ivt-tag fcfb-tag boot-length hex-byte relocated)
set(bad_files "")
foreach(kind IN LISTS bad_kinds)
  list(APPEND bad_files ${bad}/${kind}.elf ${bad}/${kind}.hex)
endforeach()
add_custom_command(OUTPUT ${bad_files}
  COMMAND Python3::Interpreter -B ${tools}/corrupt.py ${t41_elf} ${t41_hex} ${bad} ${bad_kinds}
  DEPENDS mpc3_teensy41 ${tools}/corrupt.py ${tools}/elf.py ${tools}/ihex.py
  COMMENT "Teensy 4.1: corrupted copies for the checker's failure tests"
  VERBATIM)
add_custom_target(mpc3_teensy41_bad_copies ALL DEPENDS ${bad_files})

# -B: no __pycache__ in the source tree.
set(py ${Python3_EXECUTABLE} -B)
set(expect_fail ${py} ${tools}/expect_fail.py)
add_test(NAME teensy41_check_image COMMAND ${py} ${tools}/check_image.py ${t41_elf} ${t41_hex})
# Each corruption must be caught by its own check (the message), not by any failure at all.
set(messages "IVT header" "FlexSPI configuration block: tag" "boot data: length"
             "hex and ELF differ" "hex starts at")
foreach(kind message IN ZIP_LISTS bad_kinds messages)
  add_test(NAME teensy41_check_rejects_${kind}
           COMMAND ${expect_fail} "${message}" -- ${py} ${tools}/check_image.py
                   ${bad}/${kind}.elf ${bad}/${kind}.hex)
endforeach()
add_test(NAME teensy41_size_report COMMAND ${py} ${tools}/size_report.py ${t41_elf} ${t41_budgets})
add_test(NAME teensy41_size_report_fails_dtcm
         COMMAND ${expect_fail} "DTCM static uses .* over its budget" -- ${py} ${tools}/size_report.py
                 ${t41_elf} ${t41_budgets} --dtcm-max 1024)
add_test(NAME teensy41_size_report_fails_stack
         COMMAND ${expect_fail} "stack headroom .* below the reserve" -- ${py} ${tools}/size_report.py
                 ${t41_elf} ${t41_budgets} --stack-min 1048576)
# teensy_loader_cli parses the .hex and stops at the missing board; skipped (77) without it.
add_test(NAME teensy41_loader_accepts COMMAND ${py} ${tools}/loader_accepts.py ${t41_hex})
add_test(NAME teensy41_loader_rejects_relocated
         COMMAND ${expect_fail} "loader rejected" -- ${py} ${tools}/loader_accepts.py
                 ${bad}/relocated.hex)
set_tests_properties(teensy41_loader_accepts teensy41_loader_rejects_relocated
                     PROPERTIES SKIP_RETURN_CODE 77)
