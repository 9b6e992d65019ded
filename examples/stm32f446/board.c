/* The board layer (board.h): register addresses and bits from RM0390 (STM32F446 reference
 * manual) and PM0214 (Cortex-M4 programming manual). */
#include "board.h"

#include "gnss.h"
#include "sensors.h"

#define REG32(addr) (*(volatile uint32_t*)(addr))
#define REG8(addr) (*(volatile uint8_t*)(addr))

/* ---- registers ---------------------------------------------------------------------------- */
/* RCC: reset and clock control */
#define RCC_BASE 0x40023800u
#define RCC_CR REG32(RCC_BASE + 0x00u)
#define RCC_PLLCFGR REG32(RCC_BASE + 0x04u)
#define RCC_CFGR REG32(RCC_BASE + 0x08u)
#define RCC_AHB1ENR REG32(RCC_BASE + 0x30u)
#define RCC_APB1ENR REG32(RCC_BASE + 0x40u)
#define RCC_APB2ENR REG32(RCC_BASE + 0x44u)
#define RCC_CR_HSEON (1u << 16)
#define RCC_CR_HSERDY (1u << 17)
#define RCC_CR_PLLON (1u << 24)
#define RCC_CR_PLLRDY (1u << 25)
#define RCC_PLLCFGR_PLLSRC_HSE (1u << 22)
#define RCC_AHB1ENR_GPIOAEN (1u << 0)
#define RCC_AHB1ENR_GPIOBEN (1u << 1)
#define RCC_APB1ENR_TIM2EN (1u << 0)
#define RCC_APB1ENR_PWREN (1u << 28)
#define RCC_APB2ENR_USART1EN (1u << 4)
#define RCC_APB2ENR_SYSCFGEN (1u << 14)

/* PWR: voltage scaling and over-drive (180 MHz needs scale 1 and over-drive) */
#define PWR_BASE 0x40007000u
#define PWR_CR REG32(PWR_BASE + 0x00u)
#define PWR_CSR REG32(PWR_BASE + 0x04u)
#define PWR_CR_VOS_SCALE1 (3u << 14)
#define PWR_CR_ODEN (1u << 16)
#define PWR_CR_ODSWEN (1u << 17)
#define PWR_CSR_ODRDY (1u << 16)
#define PWR_CSR_ODSWRDY (1u << 17)

/* FLASH: wait states, prefetch and the ART accelerator's caches */
#define FLASH_ACR REG32(0x40023C00u)
#define FLASH_ACR_LATENCY_5WS 5u
#define FLASH_ACR_PRFTEN (1u << 8)
#define FLASH_ACR_ICEN (1u << 9)
#define FLASH_ACR_DCEN (1u << 10)

/* GPIO ports A and B */
#define GPIOA_BASE 0x40020000u
#define GPIOB_BASE 0x40020400u
#define GPIO_MODER(port) REG32((port) + 0x00u)
#define GPIO_PUPDR(port) REG32((port) + 0x0Cu)
#define GPIO_AFRH(port) REG32((port) + 0x24u)

/* SYSCFG (which port drives each EXTI line) and EXTI */
#define SYSCFG_EXTICR1 REG32(0x40013800u + 0x08u) /* lines 0-3, 4 bits each */
#define SYSCFG_EXTICR2 REG32(0x40013800u + 0x0Cu) /* lines 4-7 */
#define EXTI_BASE 0x40013C00u
#define EXTI_IMR REG32(EXTI_BASE + 0x00u)
#define EXTI_RTSR REG32(EXTI_BASE + 0x08u)
#define EXTI_PR REG32(EXTI_BASE + 0x14u) /* pending; write 1 to clear */
#define EXTICR_PORT_B 1u

/* TIM2: a 32-bit general-purpose timer on APB1 */
#define TIM2_BASE 0x40000000u
#define TIM2_CR1 REG32(TIM2_BASE + 0x00u)
#define TIM2_DIER REG32(TIM2_BASE + 0x0Cu)
#define TIM2_SR REG32(TIM2_BASE + 0x10u)
#define TIM2_EGR REG32(TIM2_BASE + 0x14u)
#define TIM2_CNT REG32(TIM2_BASE + 0x24u)
#define TIM2_PSC REG32(TIM2_BASE + 0x28u)
#define TIM2_ARR REG32(TIM2_BASE + 0x2Cu)
#define TIM_CR1_CEN (1u << 0)
#define TIM_CR1_URS (1u << 2)
#define TIM_DIER_UIE (1u << 0)
#define TIM_SR_UIF (1u << 0)
#define TIM_EGR_UG (1u << 0)

/* USART1 on APB2 */
#define USART1_BASE 0x40011000u
#define USART1_SR REG32(USART1_BASE + 0x00u)
#define USART1_DR REG32(USART1_BASE + 0x04u)
#define USART1_BRR REG32(USART1_BASE + 0x08u)
#define USART1_CR1 REG32(USART1_BASE + 0x0Cu)
#define USART_SR_ORE (1u << 3)
#define USART_SR_RXNE (1u << 5)
#define USART_CR1_RE (1u << 2)
#define USART_CR1_RXNEIE (1u << 5)
#define USART_CR1_UE (1u << 13)

/* Cortex-M4 system control: the vector table offset and the NVIC */
#define SCB_VTOR REG32(0xE000ED08u)
#define NVIC_ISER(n) REG32(0xE000E100u + 4u * (n))
#define NVIC_IPR(irq) REG8(0xE000E400u + (irq))

/* IRQ numbers (RM0390 table 38, the vector table in startup.c) */
#define IRQ_EXTI0 6u
#define IRQ_EXTI1 7u
#define IRQ_EXTI4 10u
#define IRQ_TIM2 28u
#define IRQ_USART1 37u

#define APB1_TIMER_HZ 90000000u /* APB1 45 MHz; its timers run at twice that (APB1 prescaler > 1) */
#define APB2_HZ 90000000u
#define GNSS_BAUD 115200u

static inline uint32_t irq_save(void) {
  uint32_t primask;
  __asm volatile("mrs %0, primask\n cpsid i" : "=r"(primask) : : "memory");
  return primask;
}
static inline void irq_restore(uint32_t primask) { __asm volatile("msr primask, %0" : : "r"(primask) : "memory"); }

static void nvic_enable(uint32_t irq, uint32_t priority) {
  NVIC_IPR(irq) = (uint8_t)(priority << 4); /* the priority is in the top 4 bits */
  NVIC_ISER(irq / 32u) = 1u << (irq % 32u);
}

/* A ready flag that never comes means a dead crystal or a wrong configuration: stop here
 * (a debugger shows where) rather than run at the wrong speed. */
static void wait_for(volatile uint32_t* reg, uint32_t mask) {
  for (uint32_t i = 0; (*reg & mask) == 0u; ++i)
    if (i > 10000000u)
      for (;;) {
      }
}

/* ---- clocks ------------------------------------------------------------------------------- */
void board_init_clocks(void) {
  /* The crystal, not the internal 16 MHz RC: every IMU interval comes from this clock, and the
   * HSI's +-1 % would scale every integrated angle and velocity by as much. */
  RCC_CR |= RCC_CR_HSEON;
  wait_for(&RCC_CR, RCC_CR_HSERDY);

  RCC_APB1ENR |= RCC_APB1ENR_PWREN;
  (void)RCC_APB1ENR; /* a read back: the clock needs a few cycles before its registers respond */
  PWR_CR |= PWR_CR_VOS_SCALE1;

  /* PLL: VCO input HSE / M = 2 MHz, VCO = 2 MHz x N = 360 MHz, SYSCLK = VCO / P = 180 MHz
   * (PLLP field 0 = divide by 2); Q and R (USB, I2S) keep their reset values. */
  const uint32_t m = BOARD_HSE_HZ / 2000000u, n = 180u;
  RCC_PLLCFGR = (RCC_PLLCFGR & ~((0x3Fu << 0) | (0x1FFu << 6) | (3u << 16) | RCC_PLLCFGR_PLLSRC_HSE)) | (m << 0) |
                (n << 6) | (0u << 16) | RCC_PLLCFGR_PLLSRC_HSE;
  RCC_CR |= RCC_CR_PLLON;

  /* Over-drive while the PLL locks (RM0390 5.1.4): above 168 MHz the regulator needs it. */
  PWR_CR |= PWR_CR_ODEN;
  wait_for(&PWR_CSR, PWR_CSR_ODRDY);
  PWR_CR |= PWR_CR_ODSWEN;
  wait_for(&PWR_CSR, PWR_CSR_ODSWRDY);

  /* 5 wait states at 180 MHz and 2.7-3.6 V, with prefetch and the ART caches on */
  FLASH_ACR = FLASH_ACR_LATENCY_5WS | FLASH_ACR_PRFTEN | FLASH_ACR_ICEN | FLASH_ACR_DCEN;
  while ((FLASH_ACR & 0xFu) != FLASH_ACR_LATENCY_5WS) {
  }

  /* AHB /1 (HPRE 0), APB1 /4 (PPRE1 101b: 45 MHz, its maximum), APB2 /2 (PPRE2 100b: 90 MHz) */
  RCC_CFGR = (RCC_CFGR & ~((0xFu << 4) | (7u << 10) | (7u << 13))) | (0u << 4) | (5u << 10) | (4u << 13);
  wait_for(&RCC_CR, RCC_CR_PLLRDY);
  RCC_CFGR = (RCC_CFGR & ~3u) | 2u; /* SW = PLL */
  while (((RCC_CFGR >> 2) & 3u) != 2u) {
  }
}

/* ---- the microsecond time base ------------------------------------------------------------ */
static volatile uint32_t s_wraps;

/* TIM2 overflow: one more 2^32 us. Masked against time_us() in any context. */
void TIM2_IRQHandler(void) {
  const uint32_t primask = irq_save();
  if (TIM2_SR & TIM_SR_UIF) {
    TIM2_SR = ~TIM_SR_UIF; /* rc_w0: writing 0 clears only this flag */
    ++s_wraps;
  }
  irq_restore(primask);
}

int64_t time_us(void) {
  const uint32_t primask = irq_save();
  uint32_t hi = s_wraps;
  const uint32_t lo = TIM2_CNT;
  /* Called where the overflow interrupt cannot run yet (interrupts masked, or from an interrupt
   * of equal priority): a pending update with a small count is a wrap not yet counted. */
  if ((TIM2_SR & TIM_SR_UIF) && lo < 0x80000000u) ++hi;
  irq_restore(primask);
  return (int64_t)(((uint64_t)hi << 32) | lo);
}

static void time_base_init(void) {
  RCC_APB1ENR |= RCC_APB1ENR_TIM2EN;
  (void)RCC_APB1ENR;
  TIM2_PSC = APB1_TIMER_HZ / 1000000u - 1u; /* 90 MHz / 90 = 1 MHz */
  TIM2_ARR = 0xFFFFFFFFu;
  TIM2_CR1 = TIM_CR1_URS;  /* only an overflow raises the update interrupt */
  TIM2_EGR = TIM_EGR_UG;   /* load the prescaler now (it is buffered until an update) */
  TIM2_SR = 0;
  TIM2_DIER = TIM_DIER_UIE;
  nvic_enable(IRQ_TIM2, IRQ_PRIO_TIME);
  TIM2_CR1 |= TIM_CR1_CEN;
}

/* ---- the GNSS UART ------------------------------------------------------------------------ */
/* A single-producer (the interrupt), single-consumer (the main loop) ring. 1 KiB is 90 ms at
 * 115200 baud: far more than the longest the main loop is held up by the IMU interrupt. */
#define UART_RING_SIZE 1024u
static volatile uint8_t s_rx_ring[UART_RING_SIZE];
static volatile uint32_t s_rx_head, s_rx_tail, s_rx_lost;

void USART1_IRQHandler(void) {
  const uint32_t sr = USART1_SR;
  if (sr & (USART_SR_RXNE | USART_SR_ORE)) {
    const uint8_t byte = (uint8_t)USART1_DR; /* reading SR then DR also clears an overrun */
    if (sr & USART_SR_ORE) ++s_rx_lost;
    const uint32_t head = s_rx_head;
    if (head - s_rx_tail < UART_RING_SIZE) {
      s_rx_ring[head % UART_RING_SIZE] = byte;
      s_rx_head = head + 1u;
    } else {
      ++s_rx_lost;
    }
  }
}

bool board_uart_getc(uint8_t* byte) {
  const uint32_t tail = s_rx_tail;
  if (tail == s_rx_head) return false;
  *byte = s_rx_ring[tail % UART_RING_SIZE];
  s_rx_tail = tail + 1u;
  return true;
}

uint32_t board_uart_lost_bytes(void) { return s_rx_lost; }

static void gnss_uart_init(void) {
  RCC_AHB1ENR |= RCC_AHB1ENR_GPIOAEN;
  RCC_APB2ENR |= RCC_APB2ENR_USART1EN;
  (void)RCC_APB2ENR;
  /* PA10: alternate function 7 (USART1_RX), pull-up so that an unplugged receiver reads idle */
  GPIO_MODER(GPIOA_BASE) = (GPIO_MODER(GPIOA_BASE) & ~(3u << 20)) | (2u << 20);
  GPIO_PUPDR(GPIOA_BASE) = (GPIO_PUPDR(GPIOA_BASE) & ~(3u << 20)) | (1u << 20);
  GPIO_AFRH(GPIOA_BASE) = (GPIO_AFRH(GPIOA_BASE) & ~(0xFu << 8)) | (7u << 8);
  /* 16x oversampling: BRR = f / baud = 781.25 -> 781 (mantissa 48, fraction 13), 0.03 % off */
  USART1_BRR = (APB2_HZ + GNSS_BAUD / 2u) / GNSS_BAUD;
  USART1_CR1 = USART_CR1_UE | USART_CR1_RE | USART_CR1_RXNEIE; /* 8N1, receive only */
  nvic_enable(IRQ_USART1, IRQ_PRIO_UART);
}

/* ---- sensor interrupt lines --------------------------------------------------------------- */
static volatile bool s_mag_ready;
static volatile int64_t s_mag_t_us;

/* ADIS16505 DR: a new sample is in its output registers. The time is taken first, before the
 * SPI read, so that it is the time of the sample and not of the read. It is late by the
 * interrupt's latency: a few cycles, plus whatever holds priority 2 off (a main-loop nav_lock()
 * section, kept short for that reason). DR on a TIM2 input-capture pin would take the edge's
 * time in hardware instead. */
void EXTI0_IRQHandler(void) {
  const int64_t t = time_us();
  EXTI_PR = 1u << 0;
  imu_data_ready(t);
}

/* LSM303AGR INT_MAG: time stamped here, above the IMU interrupt's priority so that a long IMU
 * push does not delay the stamp; read over I2C in the main loop (sensors.c). */
void EXTI1_IRQHandler(void) {
  const int64_t t = time_us();
  EXTI_PR = 1u << 1;
  s_mag_t_us = t;
  s_mag_ready = true;
}

/* NEO-M8U TIMEPULSE: the rising edge is the top of a GPS second (the CFG-TP5 default). */
void EXTI4_IRQHandler(void) {
  const int64_t t = time_us();
  EXTI_PR = 1u << 4;
  gnss_timepulse(t);
}

bool board_take_mag_ready(int64_t* t_us) {
  /* Read and clear with interrupts masked (a few cycles): the time is 64 bits, two stores. */
  const uint32_t primask = irq_save();
  const bool ready = s_mag_ready;
  if (ready) {
    *t_us = s_mag_t_us;
    s_mag_ready = false;
  }
  irq_restore(primask);
  return ready;
}

static void sensor_lines_init(void) {
  RCC_AHB1ENR |= RCC_AHB1ENR_GPIOBEN;
  RCC_APB2ENR |= RCC_APB2ENR_SYSCFGEN;
  (void)RCC_APB2ENR;
  /* PB0, PB1, PB4 inputs. PB4 comes out of reset as NJTRST (JTAG): made an input here, which
   * leaves SWD debugging working. */
  GPIO_MODER(GPIOB_BASE) &= ~((3u << 0) | (3u << 2) | (3u << 8));
  SYSCFG_EXTICR1 = (SYSCFG_EXTICR1 & ~0xFFu) | (EXTICR_PORT_B << 0) | (EXTICR_PORT_B << 4);
  SYSCFG_EXTICR2 = (SYSCFG_EXTICR2 & ~0xFu) | (EXTICR_PORT_B << 0);
  const uint32_t lines = (1u << 0) | (1u << 1) | (1u << 4);
  EXTI_RTSR |= lines;
  EXTI_PR = lines; /* forget edges from before */
  EXTI_IMR |= lines;
  nvic_enable(IRQ_EXTI4, IRQ_PRIO_TIME);
  nvic_enable(IRQ_EXTI1, IRQ_PRIO_TIME);
  nvic_enable(IRQ_EXTI0, IRQ_PRIO_NAV);
}

void board_init_peripherals(void) {
  SCB_VTOR = 0x08000000u; /* the vector table at the start of flash (startup.c) */
  time_base_init();
  gnss_uart_init();
  sensor_lines_init();
}

void board_wait_for_interrupt(void) { __asm volatile("wfi"); }
