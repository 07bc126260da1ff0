/* NXP MK64FN1M0VLL12 (FRDM-K64F): program flash 1 MB at 0x00000000 (the flash
   configuration field at 0x400..0x40F), SRAM_L 64 KB at 0x1FFF0000 and SRAM_U
   192 KB at 0x20000000 (K64 Sub-Family Reference Manual, K64P144M120SF5RM rev. 2,
   §3.5 "Memories and memory interfaces", §29.3 "Flash configuration field").
   .data/.bss go to SRAM_U, heap and stack to SRAM_L. */
MEMORY
{
  FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 1M
  STACKRAM (rwx) : ORIGIN = 0x1FFF0000, LENGTH = 64K
  RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 192K
}
__stack_size = 16K;
__has_flash_config = 1;
INCLUDE sections.ld
