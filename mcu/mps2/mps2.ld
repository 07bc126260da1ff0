/* QEMU mps2-an386 (ARM AN386, Cortex-M4): ZBT SSRAM1 4 MB at 0x00000000 holds the
   image, SSRAM2/3 4 MB at 0x20000000 the data (ARM DAI 0386, memory map). The
   emulated board has more memory than the K64F; the footprint that counts is the
   K64F image's (docs/firmware.md). */
MEMORY
{
  FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 4M
  RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 3M
  STACKRAM (rwx) : ORIGIN = 0x20300000, LENGTH = 1M
}
__stack_size = 32K;
INCLUDE sections.ld
