// Reset handler and vector table of a Cortex-M4F (ARMv7-M ARM B1.5.3): the
// core exceptions here, the device interrupts filled by the board's handlers
// (weak defaults below). Reset: FPU on, .data copied, .bss zeroed, static
// constructors, main.

#include <cstdint>
#include <cstring>

#include "cortex_m.h"

extern "C" {
extern std::uint32_t __stack_top, __data_load, __data_start, __data_end, __bss_start, __bss_end;
int main();
void __libc_init_array();

[[noreturn]] void Reset_Handler() {
  using namespace ugv::mcu;
  cm::Reg(cm::kScbCpacr) |= 0xFu << 20;  // CP10, CP11 full access: the FPU
  asm volatile("dsb\n isb");
  std::memcpy(&__data_start, &__data_load,
              static_cast<std::size_t>(reinterpret_cast<char*>(&__data_end) -
                                       reinterpret_cast<char*>(&__data_start)));
  std::memset(&__bss_start, 0,
              static_cast<std::size_t>(reinterpret_cast<char*>(&__bss_end) -
                                       reinterpret_cast<char*>(&__bss_start)));
  __libc_init_array();
  main();
  for (;;) cm::WaitForInterrupt();
}

void Default_Handler() {
  for (;;) {
  }
}
void HardFault_Handler() __attribute__((weak, alias("Default_Handler")));
void SysTick_Handler() __attribute__((weak, alias("Default_Handler")));
void PendSV_Handler() __attribute__((weak, alias("Default_Handler")));
void Irq0_Handler() __attribute__((weak, alias("Default_Handler")));
void Irq1_Handler() __attribute__((weak, alias("Default_Handler")));
void Irq2_Handler() __attribute__((weak, alias("Default_Handler")));
void Irq3_Handler() __attribute__((weak, alias("Default_Handler")));
void Irq4_Handler() __attribute__((weak, alias("Default_Handler")));
void Irq5_Handler() __attribute__((weak, alias("Default_Handler")));
void Irq31_Handler() __attribute__((weak, alias("Default_Handler")));  // K64F UART0 RX/TX status
void Irq33_Handler() __attribute__((weak, alias("Default_Handler")));  // K64F UART1 RX/TX status

using Handler = void (*)();
// 16 core vectors + 48 device interrupts (enough for both boards' UARTs).
__attribute__((section(".isr_vector"), used)) const Handler g_vectors[16 + 48] = {
    reinterpret_cast<Handler>(&__stack_top), Reset_Handler, Default_Handler /*NMI*/,
    HardFault_Handler, Default_Handler /*MemManage*/, Default_Handler /*BusFault*/,
    Default_Handler /*UsageFault*/, nullptr, nullptr, nullptr, nullptr, Default_Handler /*SVCall*/,
    Default_Handler /*DebugMon*/, nullptr, PendSV_Handler, SysTick_Handler,
    // IRQ 0..47
    Irq0_Handler, Irq1_Handler, Irq2_Handler, Irq3_Handler, Irq4_Handler, Irq5_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Irq31_Handler, Default_Handler, Irq33_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler};
}
