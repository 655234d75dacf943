/* Minimal start-up for the Arm MPS2-AN386 board (Cortex-M4F): vector table, copy
 * .data, zero .bss, enable the FPU, call main, report the result by semihosting. */
#include "semihosting.h"

extern unsigned long _sidata, _sdata, _edata, _sbss, _ebss;
int main(void);
void Reset_Handler(void);
void Fault_Handler(void);

#define CPACR (*(volatile unsigned long*)0xE000ED88UL)

void Reset_Handler(void) {
  unsigned long* src = &_sidata;
  unsigned long* dst;
  for (dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  for (dst = &_sbss; dst < &_ebss;) *dst++ = 0;
  CPACR |= 0xFUL << 20; /* CP10, CP11 full access: the single-precision FPU */
  __asm__ volatile("dsb\n\tisb" ::: "memory");
  sh_exit(main());
}

void Fault_Handler(void) {
  sh_write0("fault: hard fault, memory fault, bus fault or usage fault\n");
  sh_exit(1);
}

typedef void (*vector_t)(void);

/* Reset, NMI, HardFault, MemManage, BusFault, UsageFault. The initial stack pointer
 * (word 0 of the table) is placed by the linker script: LONG(_estack). */
__attribute__((section(".isr_vector"), used)) static const vector_t vectors[6] = {
  Reset_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
};
