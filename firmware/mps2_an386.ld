/* Linker script for QEMU's mps2-an386 (Cortex-M4F), from QEMU 7.2's memory
 * map of that board ("info mtree"): ZBT SSRAM1 4 MiB at 0x00000000 holds the
 * code and the vector table (the reset VTOR is 0); ZBT SSRAM2/3 4 MiB at
 * 0x20000000 holds data, bss and the stack. QEMU loads the ELF's load
 * addresses, so .data is copied from its load address by the startup code
 * exactly as on a flash part.
 *
 * The last 4 KiB of SSRAM1 (0x003FF000) is the patient parameter sector
 * (params_blob.h): nothing is linked there; the test runs put a blob there
 * with QEMU's generic loader (-device loader,file=…,addr=0x003FF000), as a
 * programmer would write a flash sector.
 *
 * No heap: there is no heap region and no `end` symbol, and nothing defines
 * _sbrk, so malloc (and anything that reaches it) fails to link. */
MEMORY
{
  CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M - 4K
  PARAMS (r) : ORIGIN = 0x003FF000, LENGTH = 4K
  RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

ENTRY(Reset_Handler)

__params_start = ORIGIN(PARAMS);
__params_end = ORIGIN(PARAMS) + LENGTH(PARAMS);

STACK_SIZE = DEFINED(STACK_SIZE) ? STACK_SIZE : 0x8000;

SECTIONS
{
  .text :
  {
    KEEP(*(.isr_vector))
    *(.text .text.*)
    *(.rodata .rodata.*)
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

  .data :
  {
    . = ALIGN(4);
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(4);
    __data_end = .;
  } > RAM AT > CODE
  __data_load = LOADADDR(.data);

  /* Survives a reset (not zeroed, not loaded): the fault latch of startup.cpp. */
  .noinit (NOLOAD) :
  {
    . = ALIGN(4);
    *(.noinit .noinit.*)
    . = ALIGN(4);
  } > RAM

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    __bss_start = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(4);
    __bss_end = .;
  } > RAM

  .stack (NOLOAD) :
  {
    . = ALIGN(8);
    __stack_limit = .;
    . += STACK_SIZE;
    . = ALIGN(8);
    __stack_top = .;
  } > RAM

  /DISCARD/ : { *(.fini_array*) *(.fini) }
}
