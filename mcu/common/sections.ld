/* Output sections shared by the images (GNU ld). The board's script defines the
   MEMORY regions FLASH, RAM (data, bss) and STACKRAM (heap, stack) and
   __stack_size. */
ENTRY(Reset_Handler)
SECTIONS
{
  .text : {
    KEEP(*(.isr_vector))
    . = DEFINED(__has_flash_config) ? 0x400 : .;  /* K64F: the flash configuration field */
    KEEP(*(.flash_config))
    *(.text*)
    KEEP(*(.init)) KEEP(*(.fini))
    *(.rodata*)
    . = ALIGN(4);
    __preinit_array_start = .; KEEP(*(.preinit_array)) __preinit_array_end = .;
    __init_array_start = .; KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array)) __init_array_end = .;
    __fini_array_start = .; KEEP(*(.fini_array)) __fini_array_end = .;
  } > FLASH
  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH
  .data : ALIGN(4) {
    __data_start = .;
    *(.data*)
    . = ALIGN(4);
    __data_end = .;
  } > RAM AT > FLASH
  __data_load = LOADADDR(.data);
  .bss (NOLOAD) : ALIGN(4) {
    __bss_start = .;
    *(.bss*) *(COMMON)
    . = ALIGN(4);
    __bss_end = .;
  } > RAM
  .heap (NOLOAD) : ALIGN(8) {
    __heap_start = .;
    . = ORIGIN(STACKRAM) + LENGTH(STACKRAM) - __stack_size;
    __heap_end = .;
  } > STACKRAM
  .stack (NOLOAD) : ALIGN(8) {
    . = . + __stack_size;
    __stack_top = .;
  } > STACKRAM
  /DISCARD/ : { *(.ARM.attributes) }
}
