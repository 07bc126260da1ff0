// FRDM-K64F board support (docs/firmware.md, "FRDM-K64F"): clocks (120 MHz PEE
// from the board's 50 MHz reference), the H-bridge PWM on FTM0, the encoders on
// the quadrature decoders of FTM1/FTM2, the FXOS8700CQ accelerometer and
// magnetometer (on the board) and an MPU-6050 gyro on I2C0, MAVLink on UART0
// (the OpenSDA virtual serial port). Compiled and linked in CI; NOT tested on
// hardware. Register definitions: mk64f12.h.

#include <cmath>
#include <cstdio>
#include <numbers>

#include "../common/board.h"
#include "../common/cortex_m.h"
#include "../common/mcu_hal.h"
#include "../common/runtime.h"
#include "../common/uart_link.h"
#include "mk64f12.h"
#include "ugv/firmware/ram_storage.h"

namespace ugv::mcu {

using namespace k64f;

namespace {

constexpr std::uint32_t kCoreHz = 120000000;
constexpr std::uint32_t kBusHz = 60000000;

// --- Flash configuration field (§29.3.1): backdoor key, protection off, security
// off (FSEC = 0xFE: unsecured, mass erase enabled), FOPT 0xFF. A wrong value here
// can lock the chip: these are NXP's documented defaults.
__attribute__((section(".flash_config"), used)) const std::uint8_t kFlashConfig[16] = {
    0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFE, 0xFF, 0xFF, 0xFF};

void PinMux(std::uintptr_t port, int pin, std::uint32_t alt) { R32(Pcr(port, pin)) = alt << 8; }

// --- Clocks: FEI -> FBE -> PBE -> PEE (§25.5.3.1), 50 MHz / 20 * 48 = 120 MHz. ---
void InitClocks() {
  R32(kSimClkdiv1) =
      (0u << 28) | (1u << 24) | (1u << 20) | (4u << 16);  // core 120, bus 60, FlexBus 60, flash 24
  R8(kMcgC2) = 0x00;                   // external reference clock (the PHY's 50 MHz)
  R8(kMcgC1) = (2u << 6) | (7u << 3);  // CLKS = external, FRDIV = 1536
  while ((R8(kMcgS) & 0x10) != 0) {    // IREFST: FLL reference is external
  }
  while (((R8(kMcgS) >> 2) & 0x3) != 2) {  // CLKST: external clock selected
  }
  R8(kMcgC5) = 19;                   // PRDIV0: /20 = 2.5 MHz
  R8(kMcgC6) = 0x40 | 24;            // PLLS, VDIV0: x48 = 120 MHz
  while ((R8(kMcgS) & 0x20) == 0) {  // PLLST
  }
  while ((R8(kMcgS) & 0x40) == 0) {  // LOCK0
  }
  R8(kMcgC1) = (0u << 6) | (7u << 3);  // CLKS = PLL
  while (((R8(kMcgS) >> 2) & 0x3) != 3) {
  }
}

// --- UART0 on PTB16 (RX) / PTB17 (TX), ALT3, 460800 baud from the 120 MHz core clock (§52.4.3).
// ---
class K64fUart final : public UartPort {
 public:
  void Init() {
    PinMux(kPortB, 16, 3);
    PinMux(kPortB, 17, 3);
    // SBR = 120e6 / (16 * 460800) = 16.28: SBR 16, BRFA = 0.28 * 32 = 9.
    R8(kUart0 + 0x0) = 0;
    R8(kUart0 + 0x1) = 16;
    R8(kUart0 + 0xA) = 9;
    R8(kUart0 + 0x3) = 0x08 | 0x04 | 0x20;  // TE, RE, RIE
    cm::EnableIrq(kUart0StatusIrq);
  }
  void WriteBlocking(const std::uint8_t* data, std::size_t len) override {
    for (std::size_t i = 0; i < len; ++i) {
      while ((R8(kUart0 + 0x4) & 0x80) == 0) {  // TDRE
      }
      R8(kUart0 + 0x7) = data[i];
    }
  }
};
K64fUart g_uart;
UartDatagramSocket g_socket(g_uart);

// --- H-bridge: FTM0 CH0 (PTC1) left, CH1 (PTC2) right, edge-aligned at 20 kHz;
// direction on PTC3 (left) and PTC4 (right) as GPIO. |pwm| / period = duty. ---
class FtmPwm final : public firmware::PwmOut {
 public:
  static constexpr std::uint32_t kMod = kBusHz / 20000 - 1;  // 20 kHz
  void Init() {
    R32(kSimScgc6) |= 1u << 24;
    PinMux(kPortC, 1, 4);
    PinMux(kPortC, 2, 4);
    PinMux(kPortC, 3, 1);
    PinMux(kPortC, 4, 1);
    R32(kGpioC + 0x14) |= (1u << 3) | (1u << 4);
    R32(kFtm0 + 0x54) = 0x04;  // MODE.WPDIS
    R32(kFtm0 + 0x08) = kMod;
    R32(kFtm0 + 0x0C) = 0x28;  // C0SC: MSB, ELSB: high-true edge-aligned PWM
    R32(kFtm0 + 0x14) = 0x28;  // C1SC
    R32(kFtm0 + 0x10) = 0;
    R32(kFtm0 + 0x18) = 0;
    R32(kFtm0 + 0x00) = 0x08;  // SC: system clock, prescaler 1
  }
  bool Write(double left_us, double right_us) override {
    Side(0, 3, left_us);
    Side(1, 4, right_us);
    return true;
  }

 private:
  static void Side(int ch, int dir_pin, double pwm_us) {
    const double duty = std::fmin(1.0, std::fabs(pwm_us) / 20000.0);
    R32(kGpioC + (pwm_us < 0 ? 0x8 : 0x4)) = 1u << dir_pin;  // PCOR / PSOR
    R32(kFtm0 + 0x10 + 8 * static_cast<std::uintptr_t>(ch)) =
        static_cast<std::uint32_t>(duty * (kMod + 1));
  }
};

// --- Encoders: FTM1 QD on PTB0/PTB1 (left), FTM2 QD on PTB18/PTB19 (right), ALT6 (§40.4.25). ---
class FtmEncoders final : public firmware::Encoders {
 public:
  static constexpr double kCountsPerRev = 360.0;  // x4 decoding of the Devastator's encoder
  void Init() {
    R32(kSimScgc6) |= (1u << 25) | (1u << 26);
    R32(kSimScgc3) |= 1u << 24;
    for (int pin : {0, 1, 18, 19}) PinMux(kPortB, pin, 6);
    for (std::uintptr_t ftm : {kFtm1, kFtm2}) {
      R32(ftm + 0x54) = 0x04;
      R32(ftm + 0x4C) = 0;
      R32(ftm + 0x08) = 0xFFFF;
      R32(ftm + 0x80) = 0x01;  // QDCTRL.QUADEN, phase A/B mode
      R32(ftm + 0x00) = 0x08;
    }
  }
  bool Read(firmware::EncoderReading& out) override {
    const std::int64_t now = mcu::MonotonicUs();
    for (int i = 0; i < 2; ++i) {
      const auto cnt = static_cast<std::uint16_t>(R32((i == 0 ? kFtm1 : kFtm2) + 0x04));
      counts_[i] +=
          static_cast<std::int16_t>(static_cast<std::uint16_t>(cnt - last_[i]));  // 16-bit wrap
      last_[i] = cnt;
    }
    const double dt = last_us_ > 0 ? static_cast<double>(now - last_us_) * 1e-6 : 0.0;
    out.left_rad_s = dt > 0 ? static_cast<double>(counts_[0] - prev_[0]) * 2 * std::numbers::pi /
                                  kCountsPerRev / dt
                            : 0.0;
    out.right_rad_s = dt > 0 ? static_cast<double>(counts_[1] - prev_[1]) * 2 * std::numbers::pi /
                                   kCountsPerRev / dt
                             : 0.0;
    prev_[0] = counts_[0];
    prev_[1] = counts_[1];
    last_us_ = now;
    out.left_counts = counts_[0];
    out.right_counts = counts_[1];
    out.counts_per_rev = kCountsPerRev;
    return true;
  }

 private:
  std::int64_t counts_[2] = {0, 0}, prev_[2] = {0, 0}, last_us_ = 0;
  std::uint16_t last_[2] = {0, 0};
};

// --- I2C0 on PTE24 (SCL) / PTE25 (SDA), ALT5, ~400 kHz (§51.4.1.10), polled master. ---
class I2c0 {
 public:
  void Init() {
    R32(kSimScgc4) |= 1u << 6;
    PinMux(kPortE, 24, 5);
    PinMux(kPortE, 25, 5);
    R8(kI2c0 + 1) = 0x1A;  // F: MULT 1, ICR 0x1A: 60 MHz / 160 = 375 kHz
    R8(kI2c0 + 2) = 0x80;  // C1.IICEN
  }
  /// Reads n registers from reg on device addr; false on a NACK or a time-out.
  bool Read(std::uint8_t addr, std::uint8_t reg, std::uint8_t* out, int n) {
    if (!Start(addr << 1) || !Byte(reg)) return Stop(false);
    R8(kI2c0 + 2) |= 0x04;  // RSTA
    if (!Byte(static_cast<std::uint8_t>(addr << 1 | 1))) return Stop(false);
    R8(kI2c0 + 2) &= static_cast<std::uint8_t>(~0x10);  // receive
    if (n == 1) R8(kI2c0 + 2) |= 0x08;                  // TXAK on the last byte
    const std::uint8_t dummy = R8(kI2c0 + 4);           // a dummy read starts the transfer
    (void)dummy;
    for (int i = 0; i < n; ++i) {
      if (!Wait()) return Stop(false);
      if (i == n - 2) R8(kI2c0 + 2) |= 0x08;
      if (i == n - 1)
        R8(kI2c0 + 2) &= static_cast<std::uint8_t>(~0x20);  // STOP before the last read
      out[i] = R8(kI2c0 + 4);
    }
    R8(kI2c0 + 2) &= static_cast<std::uint8_t>(~0x08);
    return true;
  }
  bool Write(std::uint8_t addr, std::uint8_t reg, std::uint8_t value) {
    return Stop(Start(addr << 1) && Byte(reg) && Byte(value));
  }

 private:
  bool Start(int addr_byte) {
    R8(kI2c0 + 2) |= 0x30;  // MST, TX: START
    return Byte(static_cast<std::uint8_t>(addr_byte));
  }
  bool Byte(std::uint8_t b) {
    R8(kI2c0 + 4) = b;
    return Wait() && (R8(kI2c0 + 3) & 0x01) == 0;  // RXAK = 0: acknowledged
  }
  bool Wait() {
    for (int i = 0; i < 20000; ++i) {
      if (R8(kI2c0 + 3) & 0x02) {  // IICIF
        R8(kI2c0 + 3) = 0x02;
        return true;
      }
    }
    return false;
  }
  bool Stop(bool ok) {
    R8(kI2c0 + 2) &= static_cast<std::uint8_t>(~0x30);
    return ok;
  }
};
I2c0 g_i2c;

// FXOS8700CQ (NXP data sheet FXOS8700CQ rev. 8): address 0x1D on the FRDM-K64F,
// hybrid mode, accel ±2 g 0.244 mg/LSB (14 bit), mag 0.1 µT/LSB.
// MPU-6050 (InvenSense PS-MPU-6000A rev. 3.4) at 0x68: gyro ±500 °/s, 65.5 LSB/(°/s).
constexpr std::uint8_t kFxos = 0x1D, kMpu = 0x68;
std::int16_t Be16(const std::uint8_t* p) { return static_cast<std::int16_t>(p[0] << 8 | p[1]); }

class I2cImu final : public firmware::Imu {
 public:
  bool Init() {
    return g_i2c.Write(kFxos, 0x2A, 0x00) && g_i2c.Write(kFxos, 0x5B, 0x1F) &&
           g_i2c.Write(kFxos, 0x5C, 0x20) && g_i2c.Write(kFxos, 0x0E, 0x00) &&
           g_i2c.Write(kFxos, 0x2A, 0x0D) &&  // 200 Hz hybrid, active
           g_i2c.Write(kMpu, 0x6B, 0x00) && g_i2c.Write(kMpu, 0x1B, 0x08);
  }
  bool Read(firmware::ImuReading& out) override {
    std::uint8_t a[6], g[6];
    if (!g_i2c.Read(kFxos, 0x01, a, 6) || !g_i2c.Read(kMpu, 0x43, g, 6)) return false;
    for (int i = 0; i < 3; ++i) {
      out.accel_m_s2[i] = (Be16(a + 2 * i) >> 2) * 0.000244 * 9.80665;
      out.gyro_rad_s[i] = Be16(g + 2 * i) / 65.5 * std::numbers::pi / 180.0;
    }
    return true;
  }
};
class I2cMagnetometer final : public firmware::Magnetometer {
 public:
  bool Read(firmware::MagReading& out) override {
    std::uint8_t m[6];
    if (!g_i2c.Read(kFxos, 0x33, m, 6)) return false;
    for (int i = 0; i < 3; ++i) out.field_ut[i] = Be16(m + 2 * i) * 0.1;
    return true;
  }
};

}  // namespace

std::uint32_t BoardCoreClockHz() { return kCoreHz; }

void BoardInit() {
  R32(kSimScgc5) |= 0x1F << 9;  // ports A..E
  InitClocks();
  g_uart.Init();
}

void BoardConsoleWrite(const char*, std::size_t) {}  // the only UART carries MAVLink
[[noreturn]] void BoardExit(int) {
  cm::Reg(0xE000ED0C) = 0x05FA0004;  // SCB AIRCR: SYSRESETREQ
  for (;;) {
  }
}
const char* BoardDescription() { return "NXP FRDM-K64F (MK64FN1M0VLL12, Cortex-M4F)"; }

}  // namespace ugv::mcu

extern "C" void Irq31_Handler() {
  using namespace ugv::mcu::k64f;
  while (R8(kUart0 + 0x4) & 0x20)
    ugv::mcu::g_socket.PushFromIsr(R8(kUart0 + 0x7));  // RDRF: S1 then D
}

namespace {
// The watchdog must be off within 256 bus cycles of reset (§23.3.1): before the
// static constructors and the clock set-up.
__attribute__((constructor(101))) void DisableWatchdog() {
  using namespace ugv::mcu::k64f;
  *reinterpret_cast<volatile std::uint16_t*>(kWdogUnlock) = 0xC520;
  *reinterpret_cast<volatile std::uint16_t*>(kWdogUnlock) = 0xD928;
  *reinterpret_cast<volatile std::uint16_t*>(kWdogStctrlh) = 0x01D2;
}
}  // namespace

int main() {
  using namespace ugv;
  mcu::BoardInit();
  mcu::StartTimeBase();
  static mcu::McuClock clock;
  static mcu::Scheduler scheduler;
  static mcu::McuPlatform platform(scheduler);
  static firmware::RamStorage storage;
  static mcu::FtmPwm pwm;
  static mcu::FtmEncoders encoders;
  static mcu::I2cImu imu;
  static mcu::I2cMagnetometer mag;
  pwm.Init();
  encoders.Init();
  mcu::g_i2c.Init();
  imu.Init();  // a missing sensor shows as offline in the firmware (arming refused)
  firmware::Hal hal;
  hal.clock = &clock;
  hal.pwm = &pwm;
  hal.encoders = &encoders;
  hal.imu = &imu;
  hal.magnetometer = &mag;
  hal.storage = &storage;
  hal.socket = &mcu::g_socket;
  hal.platform = &platform;
  firmware::FirmwareOptions options;
  options.storage_enabled = false;
  options.logger_enabled = false;
  mcu::RunFirmwareImage(hal, options, scheduler, nullptr, 0);
}
