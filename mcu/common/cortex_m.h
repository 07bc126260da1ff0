#pragma once
// The few Cortex-M4 core registers the runtime uses, by address, from the
// ARMv7-M Architecture Reference Manual (ARM DDI 0403E.e): SysTick B3.3.2,
// SCB ICSR/CPACR B3.2.2 and B3.2.20, NVIC B3.4.3, DWT C1.8.

#include <cstdint>

namespace ugv::mcu::cm {

inline volatile std::uint32_t& Reg(std::uintptr_t address) {
  return *reinterpret_cast<volatile std::uint32_t*>(address);
}

inline constexpr std::uintptr_t kSysTickCsr =
    0xE000E010;  ///< ENABLE bit0, TICKINT bit1, CLKSOURCE bit2
inline constexpr std::uintptr_t kSysTickRvr = 0xE000E014;  ///< reload value (24 bits)
inline constexpr std::uintptr_t kSysTickCvr = 0xE000E018;  ///< current value (counts down)
inline constexpr std::uintptr_t kScbIcsr = 0xE000ED04;     ///< PENDSVSET bit28, PENDSTSET bit26
inline constexpr std::uintptr_t kScbShpr3 =
    0xE000ED20;  ///< SysTick bits 24..31, PendSV 16..23 (B3.2.12)
inline constexpr std::uintptr_t kScbCpacr = 0xE000ED88;  ///< CP10/CP11 full access: bits 20..23
inline constexpr std::uintptr_t kNvicIser0 =
    0xE000E100;                                         ///< interrupt set-enable, 32 IRQs per word
inline constexpr std::uintptr_t kDemcr = 0xE000EDFC;    ///< TRCENA bit24
inline constexpr std::uintptr_t kDwtCtrl = 0xE0001000;  ///< CYCCNTENA bit0
inline constexpr std::uintptr_t kDwtCyccnt = 0xE0001004;

inline void EnableIrq(int irq) {
  Reg(kNvicIser0 + 4 * static_cast<std::uintptr_t>(irq / 32)) = 1u << (irq % 32);
}
inline std::uint32_t DisableInterrupts() {
  std::uint32_t primask;
  asm volatile("mrs %0, primask\n cpsid i" : "=r"(primask)::"memory");
  return primask;
}
inline void RestoreInterrupts(std::uint32_t primask) {
  asm volatile("msr primask, %0" ::"r"(primask) : "memory");
}
inline void WaitForInterrupt() { asm volatile("wfi"); }

}  // namespace ugv::mcu::cm
