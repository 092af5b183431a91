/* QEMU's mps2-an386 (Cortex-M4F) and mps2-an500 (Cortex-M7) have the same
 * two RAMs used here (`info mtree` in QEMU 7.2): ZBT SSRAM1, 4 MiB at 0x0
 * (code, the vector table: QEMU loads the ELF there), and ZBT SSRAM 2&3,
 * 4 MiB at 0x20000000 (data, bss, stack). */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
