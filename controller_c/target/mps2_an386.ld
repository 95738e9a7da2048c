/* Memory map of qemu's mps2-an386 (Cortex-M4F): code at 0, data at
 * 0x20000000. qemu -kernel loads every segment at its load address and no
 * code copies .data from flash, so .data lives in RAM with no separate load
 * address. The names end/_end/__end__/__bss_start__/__bss_end__ are the ones
 * newlib's crt0 and sbrk expect. */
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

ENTRY(mrs_reset_handler)
__stack = ORIGIN(RAM) + LENGTH(RAM);

SECTIONS
{
    .text :
    {
        KEEP(*(.vectors))      /* the vector table must come first */
        *(.text .text.*)
        *(.rodata .rodata.*)
        KEEP(*(.init))
        KEEP(*(.fini))
        . = ALIGN(4);
        __preinit_array_start = .;
        KEEP(*(.preinit_array))
        __preinit_array_end = .;
        __init_array_start = .;
        KEEP(*(SORT(.init_array.*)))
        KEEP(*(.init_array))
        __init_array_end = .;
        __fini_array_start = .;
        KEEP(*(SORT(.fini_array.*)))
        KEEP(*(.fini_array))
        __fini_array_end = .;
        *(.eh_frame)
    } > FLASH

    .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

    .data : { *(.data .data.*) . = ALIGN(4); } > RAM

    .bss (NOLOAD) :
    {
        __bss_start__ = .;
        *(.bss .bss.*) *(COMMON)
        . = ALIGN(8);
        __bss_end__ = .;
    } > RAM

    end = .; _end = .; __end__ = .;
}
