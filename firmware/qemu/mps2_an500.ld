/* Memory of QEMU's mps2-an500 (Cortex-M7), as its memory tree shows ("info mtree"):
 *   0x00000000  4 MB  ZBT SSRAM1  (code: the vector table at 0, as VTOR resets to 0)
 *   0x20000000  4 MB  ZBT SSRAM2/3 (data, bss, stack)
 *   0x60000000 16 MB  PSRAM        (unused here)
 * No heap: the malloc trap (malloc_trap.cpp) fails any allocation. The stack size can be set with
 * -Wl,--defsym=__stack_size__=N. */
ENTRY(mpc3_qemu_reset)

MEMORY
{
  CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

PROVIDE(__stack_size__ = 256K);

SECTIONS
{
  .isr_vector :
  {
    KEEP(*(.isr_vector))
  } > CODE

  .text :
  {
    *(.text .text.* .gnu.linkonce.t.*)
    *(.glue_7 .glue_7t .vfp11_veneer .v4_bx)
    *(.rodata .rodata.* .gnu.linkonce.r.*)
    . = ALIGN(4);
  } > CODE

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > CODE
  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > CODE

  .preinit_array :
  {
    . = ALIGN(4);
    __preinit_array_start = .;
    KEEP(*(.preinit_array))
    __preinit_array_end = .;
  } > CODE
  .init_array :
  {
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > CODE
  /* Static destructors are never run; kept only so that nothing is discarded silently. */
  .fini_array :
  {
    . = ALIGN(4);
    KEEP(*(SORT(.fini_array.*)))
    KEEP(*(.fini_array))
  } > CODE

  .data :
  {
    . = ALIGN(8);
    __data_start__ = .;
    *(.data .data.* .gnu.linkonce.d.*)
    . = ALIGN(8);
    __data_end__ = .;
  } > RAM AT > CODE
  __data_load__ = LOADADDR(.data);

  .bss (NOLOAD) :
  {
    . = ALIGN(8);
    __bss_start__ = .;
    *(.bss .bss.* .gnu.linkonce.b.*)
    *(COMMON)
    . = ALIGN(8);
    __bss_end__ = .;
  } > RAM

  /* The stack: the top __stack_size__ bytes of RAM (8-byte aligned, AAPCS), painted at reset. */
  __stack_top__ = ORIGIN(RAM) + LENGTH(RAM);
  __stack_limit__ = __stack_top__ - __stack_size__;
  ASSERT(__bss_end__ <= __stack_limit__, "mps2-an500: .data + .bss overlap the stack")

  /DISCARD/ : { *(.note.GNU-stack) *(.gnu_debuglink) *(.gnu.lto_*) }
}
