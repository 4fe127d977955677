/* Memory map of the Arm MPS2 AN500 (Cortex-M7) image as emulated by qemu-system-arm -M mps2-an500:
   code at 0x00000000 (4 MB), data at 0x20000000 (4 MB). No heap section: nothing may allocate. */
ENTRY(reset_handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

/* The stack reservation: set per build by the link (firmware/baremetal/CMakeLists.txt, the
   measured high-water mark plus margin, checked by tests/target/step_report.py). */
_stack_size = DEFINED(_stack_size) ? _stack_size : 64K;

SECTIONS
{
  .vectors : { KEEP(*(.vectors)) } > FLASH
  .text : { *(.text*) *(.rodata*) } > FLASH
  .ARM.exidx : { *(.ARM.exidx*) } > FLASH
  .init_array : {
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH
  _data_load = LOADADDR(.data);
  .data : { _data_start = .; *(.data*) _data_end = .; } > RAM AT > FLASH
  .bss (NOLOAD) : { _bss_start = .; *(.bss*) *(COMMON) _bss_end = .; } > RAM
  .stack (NOLOAD) : { . = ALIGN(8); _stack_bottom = .; . += _stack_size; _stack_top = .; } > RAM
  /* newlib-nano's sbrk (only linked if something allocates, which the symbol check forbids). */
  end = .;
}
