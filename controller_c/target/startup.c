/* Vector table and reset handler of the qemu mps2-an386 test program. */
#include <stdint.h>
#include <stdlib.h>

extern void _start(void);        /* newlib crt0: stack, .bss, argv, main, exit */
extern uint32_t __stack;         /* top of RAM, from the linker script */

void mrs_reset_handler(void);
void mrs_fault_handler(void);

#define CPACR (*(volatile uint32_t *)0xE000ED88u)

void mrs_reset_handler(void)
{
    /* Full access to CP10/CP11 (bits 20-23) before any float instruction:
     * crt0 and libm use the FPU with -mfloat-abi=hard. */
    CPACR |= 0xFu << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    _start();
    for (;;) {
    }
}

/* A fault ends the run with a distinct status instead of hanging qemu. */
void mrs_fault_handler(void)
{
    _Exit(70);
}

typedef void (*mrs_vector_t)(void);

/* Initial stack pointer, then reset, NMI, HardFault, MemManage, BusFault,
 * UsageFault. SysTick runs without its interrupt, so nothing else is needed. */
__attribute__((section(".vectors"), used)) static const uintptr_t mrs_vectors[7] = {
    (uintptr_t)&__stack,
    (uintptr_t)mrs_reset_handler,
    (uintptr_t)mrs_fault_handler,
    (uintptr_t)mrs_fault_handler,
    (uintptr_t)mrs_fault_handler,
    (uintptr_t)mrs_fault_handler,
    (uintptr_t)mrs_fault_handler,
};
