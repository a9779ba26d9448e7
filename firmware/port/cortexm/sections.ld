/* Sections shared by both ports; the port's .ld defines MEMORY (FLASH, SRAM) first. */
ENTRY(Reset_Handler)
_estack = ORIGIN(SRAM) + LENGTH(SRAM);

SECTIONS
{
    .text : {
        KEEP(*(.isr_vector))
        *(.text*)
        *(.rodata*)
        . = ALIGN(4);
    } > FLASH
    .ARM.exidx : { *(.ARM.exidx*) } > FLASH
    _sidata = LOADADDR(.data);
    .data : {
        _sdata = .;
        *(.data*)
        . = ALIGN(4);
        _edata = .;
    } > SRAM AT > FLASH
    .bss (NOLOAD) : {
        _sbss = .;
        *(.bss*)
        *(COMMON)
        . = ALIGN(4);
        _ebss = .;
    } > SRAM
    .noinit (NOLOAD) : {
        *(.noinit*)          /* survives a reset: the fault handler's note (reset_note.c) */
        . = ALIGN(4);
    } > SRAM
    /DISCARD/ : { *(.ARM.attributes) }
}
