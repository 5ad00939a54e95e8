/* qmpc target runtime: linker script for QEMU's mps2-an386 board (Cortex-M4 with FPU).
 *
 * Memory map of QEMU 7.2 (hw/arm/mps2.c) for AN386, the same as AN385's: ZBT SSRAM1, 4 MB at
 * 0x00000000, and ZBT SSRAM2&3, 4 MB at 0x20000000 (each mirrored 4 MB higher), block RAM at
 * 0x01000000 and PSRAM at 0x21000000 (16 MB), not used here. The core fetches its vector table
 * from address 0. QEMU loads the ELF's segments at their load addresses: SSRAM1 is RAM in QEMU,
 * but the program treats it as flash (code, constants and the initial values of .data).
 *
 * The stack sits at the bottom of the data RAM, so that an overflow runs into the unmapped
 * region below 0x20000000 rather than into .data; its size is __qmpc_stack_size (8 KB unless
 * the link defines it, e.g. -Wl,--defsym=__qmpc_stack_size=0x4000). */
MEMORY
{
  CODE (rx) : ORIGIN = 0x00000000, LENGTH = 4M
  DATA (rw) : ORIGIN = 0x20000000, LENGTH = 4M
}

ENTRY(qmpc_reset_handler)
/* The vector table is in startup.o, which nothing else refers to: make the link take it. */
EXTERN(qmpc_vector_table)
__qmpc_stack_size = DEFINED(__qmpc_stack_size) ? __qmpc_stack_size : 8K;

SECTIONS
{
  .text :
  {
    KEEP(*(.vectors))
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > CODE

  /* Unwinding tables: libgcc's helpers carry them even when the program has no exceptions. */
  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > CODE
  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > CODE

  /* Static constructors, run by the reset handler in this order. */
  .init_array : ALIGN(4)
  {
    __qmpc_init_array_start = .;
    KEEP(*(.preinit_array))
    KEEP(*(SORT_BY_INIT_PRIORITY(.init_array.*)))
    KEEP(*(.init_array))
    __qmpc_init_array_end = .;
  } > CODE

  .stack (NOLOAD) : ALIGN(8)
  {
    __qmpc_stack_bottom = .;
    . += __qmpc_stack_size;
    . = ALIGN(8);
    __qmpc_stack_top = .;
  } > DATA

  .data : ALIGN(4)
  {
    __qmpc_data_start = .;
    *(.data .data.*)
    . = ALIGN(4);
    __qmpc_data_end = .;
  } > DATA AT > CODE
  __qmpc_data_load = LOADADDR(.data);

  .bss (NOLOAD) : ALIGN(4)
  {
    __qmpc_bss_start = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(4);
    __qmpc_bss_end = .;
  } > DATA
}
