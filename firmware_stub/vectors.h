/*
 * The Cortex-M3 exception handlers of the vector table (startup.c). startup.c defines each as a weak alias of
 * Default_Handler; a file that handles one defines it with this name (main.c: SysTick_Handler).
 */
#ifndef VECTORS_H
#define VECTORS_H

#include <stdint.h>

typedef void (*vector_t)(void);

extern const vector_t vector_table[16];

void Reset_Handler(void);
void Default_Handler(void);
void NMI_Handler(void);
void HardFault_Handler(void);
void MemManage_Handler(void);
void BusFault_Handler(void);
void UsageFault_Handler(void);
void SVC_Handler(void);
void DebugMon_Handler(void);
void PendSV_Handler(void);
void SysTick_Handler(void);

#endif /* VECTORS_H */
