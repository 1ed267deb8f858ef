/* Teensy 4.1 (i.MX RT1062) memory, with the FlexRAM split of flexram.hpp:
 *   FLASH  0x60000000  W25Q64JV through FlexSPI (XIP). 8 MB; the last 256 KB are not ours
 *                      (teensy_loader_cli refuses addresses from 0x607C0000: EEPROM emulation
 *                      and the recovery image), so the region is 7936 KB.
 *   ITCM   0x00000000  128 KB (FlexRAM banks 0-3): all code but the reset handler, copied at reset
 *   DTCM   0x20000000  256 KB (FlexRAM banks 4-11): .data, .rodata, .bss, the stack at the top
 *   OCRAM  0x20200000  512 KB (OCRAM2, not FlexRAM): .ocram for large buffers, zeroed by nobody
 * The flash image: the FlexSPI configuration block at 0x60000000, the IVT and boot data at
 * 0x60001000 (boot_header.cpp), the vector table, the reset handler, then the load images of the
 * ITCM and DTCM sections (.text.itcm, .data), which the reset handler copies (startup.cpp). No heap: nothing may call
 * malloc (tools/check_image.py fails on any allocator symbol). The stack may use all the DTCM
 * above .bss; at least __stack_reserve__ bytes (-Wl,--defsym=__stack_reserve__=N) must be free. */
ENTRY(mpc3_t41_reset)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x60000000, LENGTH = 0x7C0000
  ITCM  (rwx) : ORIGIN = 0x00000000, LENGTH = 128K
  DTCM  (rw)  : ORIGIN = 0x20000000, LENGTH = 256K
  OCRAM (rw)  : ORIGIN = 0x20200000, LENGTH = 512K
}

PROVIDE(__stack_reserve__ = 32K);

SECTIONS
{
  .boot_flexspi ORIGIN(FLASH) :
  {
    __flash_start__ = .;
    KEEP(*(.boot.flexspi))
  } > FLASH
  ASSERT(SIZEOF(.boot_flexspi) == 512, "the FlexSPI configuration block is 512 bytes")

  .boot_ivt ORIGIN(FLASH) + 0x1000 :
  {
    KEEP(*(.boot.ivt))
    KEEP(*(.boot.data))
  } > FLASH
  ASSERT(SIZEOF(.boot_ivt) == 48, "IVT (32 bytes) then boot data (16 bytes)")

  .vectors : ALIGN(1024)
  {
    KEEP(*(.vectors))
  } > FLASH

  /* Runs from flash: the reset handler and what it reads before the copy. */
  .flashtext :
  {
    *(.flashtext .flashtext.*)
    *(.flashrodata .flashrodata.*)
    . = ALIGN(4);
  } > FLASH

  .preinit_array :
  {
    . = ALIGN(4);
    __preinit_array_start = .;
    KEEP(*(.preinit_array))
    __preinit_array_end = .;
  } > FLASH
  .init_array :
  {
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH
  /* Static destructors never run; kept only so that nothing is discarded silently. */
  .fini_array :
  {
    . = ALIGN(4);
    KEEP(*(SORT(.fini_array.*)))
    KEEP(*(.fini_array))
  } > FLASH

  .text.itcm :
  {
    . = ALIGN(8);
    __itcm_start__ = .;
    /* No function at address 0, where a null function pointer points. */
    LONG(0) LONG(0)
    *(.text .text.* .gnu.linkonce.t.*)
    *(.glue_7 .glue_7t .vfp11_veneer .v4_bx)
    . = ALIGN(8);
    __itcm_end__ = .;
  } > ITCM AT > FLASH
  __itcm_load__ = LOADADDR(.text.itcm);

  .data :
  {
    . = ALIGN(8);
    __data_start__ = .;
    *(.rodata .rodata.* .gnu.linkonce.r.*)
    /* Unwind tables (none with -fno-exceptions but libgcc's): in the copied data, as their
     * 31-bit relative offsets reach ITCM from DTCM but not from flash. */
    . = ALIGN(4);
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
    *(.ARM.extab* .gnu.linkonce.armextab.*)
    *(.data .data.* .gnu.linkonce.d.*)
    . = ALIGN(8);
    __data_end__ = .;
  } > DTCM AT > FLASH
  __data_load__ = LOADADDR(.data);

  .bss (NOLOAD) :
  {
    . = ALIGN(8);
    __bss_start__ = .;
    *(.bss .bss.* .gnu.linkonce.b.*)
    *(COMMON)
    . = ALIGN(8);
    __bss_end__ = .;
  } > DTCM

  .ocram (NOLOAD) :
  {
    *(.ocram .ocram.*)
  } > OCRAM

  __flash_image_end__ = LOADADDR(.data) + SIZEOF(.data);
  __flash_image_size__ = __flash_image_end__ - __flash_start__;

  /* The stack: from the top of the DTCM down (8-byte aligned, AAPCS). */
  __stack_top__ = ORIGIN(DTCM) + LENGTH(DTCM);
  ASSERT(__bss_end__ + __stack_reserve__ <= __stack_top__, "DTCM: .data + .bss leave less than __stack_reserve__ for the stack")

  /DISCARD/ : { *(.note.GNU-stack) *(.gnu_debuglink) *(.gnu.lto_*) }
}
