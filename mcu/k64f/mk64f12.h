#pragma once
// Minimal register definitions of the NXP MK64FN1M0VLL12 (FRDM-K64F), written by
// hand from the K64 Sub-Family Reference Manual (K64P144M120SF5RM, rev. 2,
// January 2014); no packaged copy of NXP's device headers exists in Debian.
// Chapter numbers are the manual's. Only what board_k64f.cpp uses.

#include <cstdint>

namespace ugv::mcu::k64f {

inline volatile std::uint32_t& R32(std::uintptr_t a) {
  return *reinterpret_cast<volatile std::uint32_t*>(a);
}
inline volatile std::uint8_t& R8(std::uintptr_t a) {
  return *reinterpret_cast<volatile std::uint8_t*>(a);
}

// §23.6 WDOG: unlock sequence, then STCTRLH.WDOGEN = 0.
inline constexpr std::uintptr_t kWdogStctrlh = 0x40052000, kWdogUnlock = 0x4005200E;
// §12.2 SIM: clock gates and dividers.
inline constexpr std::uintptr_t kSimScgc4 = 0x40048034;    ///< bit6 I2C0, bit10 UART0
inline constexpr std::uintptr_t kSimScgc5 = 0x40048038;    ///< bits 9..13 PORTA..PORTE
inline constexpr std::uintptr_t kSimScgc6 = 0x4004803C;    ///< bit24 FTM0, bit25 FTM1, bit26 FTM2
inline constexpr std::uintptr_t kSimScgc3 = 0x40048030;    ///< bit24 FTM2 (second gate)
inline constexpr std::uintptr_t kSimClkdiv1 = 0x40048044;  ///< OUTDIV1..4 at bits 28, 24, 20, 16
// §25.3 MCG and §26.71 OSC.
inline constexpr std::uintptr_t kMcgC1 = 0x40064000, kMcgC2 = 0x40064001, kMcgC5 = 0x40064004,
                                kMcgC6 = 0x40064005, kMcgS = 0x40064006, kMcgC7 = 0x4006400C;
// §11.5 PORT pin control: PCR n at base + 4 n; MUX at bits 8..10.
inline constexpr std::uintptr_t kPortA = 0x40049000, kPortB = 0x4004A000, kPortC = 0x4004B000,
                                kPortE = 0x4004D000;
inline std::uintptr_t Pcr(std::uintptr_t port, int pin) {
  return port + 4 * static_cast<std::uintptr_t>(pin);
}
// §55.2 GPIO: PDOR +0x0, PSOR +0x4, PCOR +0x8, PDDR +0x14.
inline constexpr std::uintptr_t kGpioC = 0x400FF080;
// §40.3 FTM: SC +0x0, CNT +0x4, MOD +0x8, CnSC +0xC+8n, CnV +0x10+8n, CNTIN +0x4C,
// MODE +0x54, QDCTRL +0x80.
inline constexpr std::uintptr_t kFtm0 = 0x40038000, kFtm1 = 0x40039000, kFtm2 = 0x400B8000;
// §51.3 I2C: A1 +0, F +1, C1 +2, S +3, D +4.
inline constexpr std::uintptr_t kI2c0 = 0x40066000;
// §52.3 UART: BDH +0, BDL +1, C1 +2, C2 +3, S1 +4, D +7, C4 +0xA.
inline constexpr std::uintptr_t kUart0 = 0x4006A000;
inline constexpr int kUart0StatusIrq = 31;  ///< §3.2.2.3 vector 47: UART0 status sources

}  // namespace ugv::mcu::k64f
