/* STM32F446 start-up: the vector table (RM0390 table 38: the Cortex-M4 exceptions and the
 * 97 peripheral interrupts) and the reset handler. Every handler is a weak alias of
 * Default_Handler; board.c defines the ones the firmware uses (TIM2, EXTI0, EXTI1, EXTI4,
 * USART1). */
#include <stdint.h>

extern uint32_t _estack;                       /* top of RAM (stm32f446.ld) */
extern uint32_t _sidata, _sdata, _edata;       /* .data: load address in flash, place in RAM */
extern uint32_t _sbss, _ebss;                  /* .bss */
extern void (*__preinit_array_start[])(void);  /* C++ static constructors (imunav_online.cpp) */
extern void (*__preinit_array_end[])(void);
extern void (*__init_array_start[])(void);
extern void (*__init_array_end[])(void);

int main(void);
void Reset_Handler(void);

/* An exception or interrupt without a handler of its own, or a fault: stop here. The active
 * exception number is in IPSR (a debugger shows it); 3 is a HardFault. */
void Default_Handler(void) {
  for (;;) {
  }
}

#define DEFAULT __attribute__((weak, alias("Default_Handler")))
void NMI_Handler(void) DEFAULT;
void HardFault_Handler(void) DEFAULT;
void MemManage_Handler(void) DEFAULT;
void BusFault_Handler(void) DEFAULT;
void UsageFault_Handler(void) DEFAULT;
void SVC_Handler(void) DEFAULT;
void DebugMon_Handler(void) DEFAULT;
void PendSV_Handler(void) DEFAULT;
void SysTick_Handler(void) DEFAULT;
void WWDG_IRQHandler(void) DEFAULT;
void PVD_IRQHandler(void) DEFAULT;
void TAMP_STAMP_IRQHandler(void) DEFAULT;
void RTC_WKUP_IRQHandler(void) DEFAULT;
void FLASH_IRQHandler(void) DEFAULT;
void RCC_IRQHandler(void) DEFAULT;
void EXTI0_IRQHandler(void) DEFAULT;
void EXTI1_IRQHandler(void) DEFAULT;
void EXTI2_IRQHandler(void) DEFAULT;
void EXTI3_IRQHandler(void) DEFAULT;
void EXTI4_IRQHandler(void) DEFAULT;
void DMA1_Stream0_IRQHandler(void) DEFAULT;
void DMA1_Stream1_IRQHandler(void) DEFAULT;
void DMA1_Stream2_IRQHandler(void) DEFAULT;
void DMA1_Stream3_IRQHandler(void) DEFAULT;
void DMA1_Stream4_IRQHandler(void) DEFAULT;
void DMA1_Stream5_IRQHandler(void) DEFAULT;
void DMA1_Stream6_IRQHandler(void) DEFAULT;
void ADC_IRQHandler(void) DEFAULT;
void CAN1_TX_IRQHandler(void) DEFAULT;
void CAN1_RX0_IRQHandler(void) DEFAULT;
void CAN1_RX1_IRQHandler(void) DEFAULT;
void CAN1_SCE_IRQHandler(void) DEFAULT;
void EXTI9_5_IRQHandler(void) DEFAULT;
void TIM1_BRK_TIM9_IRQHandler(void) DEFAULT;
void TIM1_UP_TIM10_IRQHandler(void) DEFAULT;
void TIM1_TRG_COM_TIM11_IRQHandler(void) DEFAULT;
void TIM1_CC_IRQHandler(void) DEFAULT;
void TIM2_IRQHandler(void) DEFAULT;
void TIM3_IRQHandler(void) DEFAULT;
void TIM4_IRQHandler(void) DEFAULT;
void I2C1_EV_IRQHandler(void) DEFAULT;
void I2C1_ER_IRQHandler(void) DEFAULT;
void I2C2_EV_IRQHandler(void) DEFAULT;
void I2C2_ER_IRQHandler(void) DEFAULT;
void SPI1_IRQHandler(void) DEFAULT;
void SPI2_IRQHandler(void) DEFAULT;
void USART1_IRQHandler(void) DEFAULT;
void USART2_IRQHandler(void) DEFAULT;
void USART3_IRQHandler(void) DEFAULT;
void EXTI15_10_IRQHandler(void) DEFAULT;
void RTC_Alarm_IRQHandler(void) DEFAULT;
void OTG_FS_WKUP_IRQHandler(void) DEFAULT;
void TIM8_BRK_TIM12_IRQHandler(void) DEFAULT;
void TIM8_UP_TIM13_IRQHandler(void) DEFAULT;
void TIM8_TRG_COM_TIM14_IRQHandler(void) DEFAULT;
void TIM8_CC_IRQHandler(void) DEFAULT;
void DMA1_Stream7_IRQHandler(void) DEFAULT;
void FMC_IRQHandler(void) DEFAULT;
void SDIO_IRQHandler(void) DEFAULT;
void TIM5_IRQHandler(void) DEFAULT;
void SPI3_IRQHandler(void) DEFAULT;
void UART4_IRQHandler(void) DEFAULT;
void UART5_IRQHandler(void) DEFAULT;
void TIM6_DAC_IRQHandler(void) DEFAULT;
void TIM7_IRQHandler(void) DEFAULT;
void DMA2_Stream0_IRQHandler(void) DEFAULT;
void DMA2_Stream1_IRQHandler(void) DEFAULT;
void DMA2_Stream2_IRQHandler(void) DEFAULT;
void DMA2_Stream3_IRQHandler(void) DEFAULT;
void DMA2_Stream4_IRQHandler(void) DEFAULT;
void CAN2_TX_IRQHandler(void) DEFAULT;
void CAN2_RX0_IRQHandler(void) DEFAULT;
void CAN2_RX1_IRQHandler(void) DEFAULT;
void CAN2_SCE_IRQHandler(void) DEFAULT;
void OTG_FS_IRQHandler(void) DEFAULT;
void DMA2_Stream5_IRQHandler(void) DEFAULT;
void DMA2_Stream6_IRQHandler(void) DEFAULT;
void DMA2_Stream7_IRQHandler(void) DEFAULT;
void USART6_IRQHandler(void) DEFAULT;
void I2C3_EV_IRQHandler(void) DEFAULT;
void I2C3_ER_IRQHandler(void) DEFAULT;
void OTG_HS_EP1_OUT_IRQHandler(void) DEFAULT;
void OTG_HS_EP1_IN_IRQHandler(void) DEFAULT;
void OTG_HS_WKUP_IRQHandler(void) DEFAULT;
void OTG_HS_IRQHandler(void) DEFAULT;
void DCMI_IRQHandler(void) DEFAULT;
void FPU_IRQHandler(void) DEFAULT;
void SPI4_IRQHandler(void) DEFAULT;
void SAI1_IRQHandler(void) DEFAULT;
void SAI2_IRQHandler(void) DEFAULT;
void QUADSPI_IRQHandler(void) DEFAULT;
void CEC_IRQHandler(void) DEFAULT;
void SPDIF_RX_IRQHandler(void) DEFAULT;
void FMPI2C1_EV_IRQHandler(void) DEFAULT;
void FMPI2C1_ER_IRQHandler(void) DEFAULT;

typedef void (*handler_t)(void);

/* Word 0 is the initial stack pointer, then one handler address per exception (0: reserved).
 * The core reads it at 0x00000000, where flash is aliased when booting from flash, and then
 * at SCB->VTOR (board.c sets it to 0x08000000). */
struct vector_table {
  const uint32_t* initial_sp;
  handler_t handlers[15 + 97];
};

__attribute__((section(".isr_vector"), used)) const struct vector_table g_vector_table = {
    &_estack,
    {
        /* Cortex-M4 exceptions 1-15 */
        Reset_Handler, NMI_Handler, HardFault_Handler, MemManage_Handler, BusFault_Handler, UsageFault_Handler, 0, 0,
        0, 0, SVC_Handler, DebugMon_Handler, 0, PendSV_Handler, SysTick_Handler,
        /* IRQ 0-9 */
        WWDG_IRQHandler, PVD_IRQHandler, TAMP_STAMP_IRQHandler, RTC_WKUP_IRQHandler, FLASH_IRQHandler, RCC_IRQHandler,
        EXTI0_IRQHandler, EXTI1_IRQHandler, EXTI2_IRQHandler, EXTI3_IRQHandler,
        /* 10-19 */
        EXTI4_IRQHandler, DMA1_Stream0_IRQHandler, DMA1_Stream1_IRQHandler, DMA1_Stream2_IRQHandler,
        DMA1_Stream3_IRQHandler, DMA1_Stream4_IRQHandler, DMA1_Stream5_IRQHandler, DMA1_Stream6_IRQHandler,
        ADC_IRQHandler, CAN1_TX_IRQHandler,
        /* 20-29 */
        CAN1_RX0_IRQHandler, CAN1_RX1_IRQHandler, CAN1_SCE_IRQHandler, EXTI9_5_IRQHandler, TIM1_BRK_TIM9_IRQHandler,
        TIM1_UP_TIM10_IRQHandler, TIM1_TRG_COM_TIM11_IRQHandler, TIM1_CC_IRQHandler, TIM2_IRQHandler, TIM3_IRQHandler,
        /* 30-39 */
        TIM4_IRQHandler, I2C1_EV_IRQHandler, I2C1_ER_IRQHandler, I2C2_EV_IRQHandler, I2C2_ER_IRQHandler,
        SPI1_IRQHandler, SPI2_IRQHandler, USART1_IRQHandler, USART2_IRQHandler, USART3_IRQHandler,
        /* 40-49 */
        EXTI15_10_IRQHandler, RTC_Alarm_IRQHandler, OTG_FS_WKUP_IRQHandler, TIM8_BRK_TIM12_IRQHandler,
        TIM8_UP_TIM13_IRQHandler, TIM8_TRG_COM_TIM14_IRQHandler, TIM8_CC_IRQHandler, DMA1_Stream7_IRQHandler,
        FMC_IRQHandler, SDIO_IRQHandler,
        /* 50-59 */
        TIM5_IRQHandler, SPI3_IRQHandler, UART4_IRQHandler, UART5_IRQHandler, TIM6_DAC_IRQHandler, TIM7_IRQHandler,
        DMA2_Stream0_IRQHandler, DMA2_Stream1_IRQHandler, DMA2_Stream2_IRQHandler, DMA2_Stream3_IRQHandler,
        /* 60-69 (61, 62 reserved on the F446) */
        DMA2_Stream4_IRQHandler, 0, 0, CAN2_TX_IRQHandler, CAN2_RX0_IRQHandler, CAN2_RX1_IRQHandler,
        CAN2_SCE_IRQHandler, OTG_FS_IRQHandler, DMA2_Stream5_IRQHandler, DMA2_Stream6_IRQHandler,
        /* 70-79 (79 reserved) */
        DMA2_Stream7_IRQHandler, USART6_IRQHandler, I2C3_EV_IRQHandler, I2C3_ER_IRQHandler,
        OTG_HS_EP1_OUT_IRQHandler, OTG_HS_EP1_IN_IRQHandler, OTG_HS_WKUP_IRQHandler, OTG_HS_IRQHandler,
        DCMI_IRQHandler, 0,
        /* 80-89 (80, 82, 83, 85, 86, 88, 89 reserved) */
        0, FPU_IRQHandler, 0, 0, SPI4_IRQHandler, 0, 0, SAI1_IRQHandler, 0, 0,
        /* 90-96 (90 reserved) */
        0, SAI2_IRQHandler, QUADSPI_IRQHandler, CEC_IRQHandler, SPDIF_RX_IRQHandler, FMPI2C1_EV_IRQHandler,
        FMPI2C1_ER_IRQHandler,
    },
};

void Reset_Handler(void) {
  /* The FPU first (CPACR: CP10 and CP11 full access): the code is built for the hardware FPU,
   * and any floating-point instruction before this would fault. */
  *(volatile uint32_t*)0xE000ED88u |= 0xFu << 20;
  __asm volatile("dsb\n isb" : : : "memory");

  /* .data from its copy in flash, .bss to zero (the linker script aligns both to 4 bytes) */
  const uint32_t* src = &_sidata;
  for (uint32_t* dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  for (uint32_t* dst = &_sbss; dst < &_ebss;) *dst++ = 0;

  for (void (**f)(void) = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
  for (void (**f)(void) = __init_array_start; f < __init_array_end; ++f) (*f)();

  main();
  for (;;) {
  }
}
