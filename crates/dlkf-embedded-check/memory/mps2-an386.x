/* QEMU's MPS2-AN386 board (Cortex-M4): 4 MiB code SRAM at 0, 4 MiB data SRAM (scripts/m4-instructions.sh) */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4096K
  RAM : ORIGIN = 0x20000000, LENGTH = 4096K
}
