#include "board_mps2.h"

#include <cstring>

#include "../common/board.h"
#include "../common/cortex_m.h"

namespace ugv::mcu {

namespace {
// CMSDK APB UART registers (DDI 0479C §4.3.2): DATA, STATE (bit0 TX full, bit1 RX
// full), CTRL (bit0 TX enable, bit1 RX enable, bit3 RX interrupt enable),
// INTSTATUS/INTCLEAR (bit1 RX), BAUDDIV (>= 16).
constexpr std::uintptr_t kData = 0x00, kState = 0x04, kCtrl = 0x08, kIntClear = 0x0C,
                         kBaudDiv = 0x10;
constexpr std::uint32_t kSysClkHz = 25000000;  // AN386: 25 MHz FPGA system clock
constexpr std::uintptr_t kUart0 = 0x40004000;
constexpr int kUart0RxIrq = 0;  // AN386 interrupt map: UART0 RX 0, TX 1

constexpr int kSysWrite0 = 0x04, kSysExit = 0x18;
constexpr int kAdpStoppedApplicationExit = 0x20026, kAdpStoppedRunTimeError = 0x20023;
}  // namespace

namespace mps2 {

int Semihost(int op, const void* arg) {
  register int r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

void CmsdkUart::Init(int rx_irq) {
  cm::Reg(base_ + kBaudDiv) = kSysClkHz / 115200;
  cm::Reg(base_ + kCtrl) = 0x1 | 0x2 | 0x4 | 0x8;  // TX, RX, TX and RX interrupts
  cm::EnableIrq(rx_irq);
  cm::EnableIrq(rx_irq + 1);  // TX: wakes the writer below
}

void CmsdkUart::WriteBlocking(const std::uint8_t* data, std::size_t len) {
  for (std::size_t i = 0; i < len; ++i) {
    // Sleep until the TX interrupt says the register is free: spinning on the
    // register would keep the emulator's device thread from serving the line.
    while (cm::Reg(base_ + kState) & 0x1) cm::WaitForInterrupt();
    cm::Reg(base_ + kData) = data[i];
  }
}

void CmsdkUart::ServiceRx(UartDatagramSocket& sink) {
  cm::Reg(base_ + kIntClear) = 0x2;
  while (cm::Reg(base_ + kState) & 0x2)
    sink.PushFromIsr(static_cast<std::uint8_t>(cm::Reg(base_ + kData)));
}

CmsdkUart& MavlinkUart() {
  static CmsdkUart uart(kUart0);
  return uart;
}
UartDatagramSocket& MavlinkSocket() {
  static UartDatagramSocket socket(MavlinkUart());
  return socket;
}

}  // namespace mps2

std::uint32_t BoardCoreClockHz() { return kSysClkHz; }

void BoardInit() {
  mps2::MavlinkSocket();
  mps2::MavlinkUart().Init(kUart0RxIrq);
}

void BoardConsoleWrite(const char* text, std::size_t len) {
  char chunk[129];
  while (len > 0) {
    const std::size_t n = len < 128 ? len : 128;
    std::memcpy(chunk, text, n);
    chunk[n] = '\0';
    mps2::Semihost(kSysWrite0, chunk);
    text += n;
    len -= n;
  }
}

void BoardExit(int code) {
  mps2::Semihost(kSysExit, reinterpret_cast<const void*>(code == 0 ? kAdpStoppedApplicationExit
                                                                   : kAdpStoppedRunTimeError));
  for (;;) {
  }
}

const char* BoardDescription() { return "ARM MPS2 AN386 (Cortex-M4F), emulated by QEMU"; }

}  // namespace ugv::mcu

extern "C" void Irq1_Handler() { ugv::mcu::cm::Reg(0x40004000 + 0x0C) = 0x1; }  // UART0 TX: clear
extern "C" void Irq0_Handler() {
  ugv::mcu::mps2::MavlinkUart().ServiceRx(ugv::mcu::mps2::MavlinkSocket());
}
