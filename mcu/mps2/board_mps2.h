#pragma once
// QEMU mps2-an386 board: CMSDK APB UARTs (ARM DDI 0479C, "Cortex-M System
// Design Kit", §4.3 UART) at 0x40004000 + 0x1000·n; in QEMU UART n is the n-th
// -serial chardev. UART0 carries MAVLink; the console is semihosting.

#include "../common/uart_link.h"

namespace ugv::mcu::mps2 {

class CmsdkUart final : public UartPort {
 public:
  explicit CmsdkUart(std::uintptr_t base) : base_(base) {}
  /// Enables TX, RX and the RX interrupt (IRQ rx_irq).
  void Init(int rx_irq);
  void WriteBlocking(const std::uint8_t* data, std::size_t len) override;
  /// Drains the receive register into the socket's ring (the RX interrupt).
  void ServiceRx(UartDatagramSocket& sink);

 private:
  std::uintptr_t base_;
};

/// An ARM semihosting call (ARM IHI 0098, "Semihosting for AArch32 and AArch64":
/// BKPT 0xAB, operation in r0, parameter block in r1); QEMU serves it with
/// -semihosting-config enable=on,target=native. Returns r0.
int Semihost(int op, const void* arg);

CmsdkUart& MavlinkUart();
/// The socket fed by UART0's receive interrupt.
UartDatagramSocket& MavlinkSocket();

}  // namespace ugv::mcu::mps2
