// The emulated board's firmware image (simulation in hardware, as PX4's SIH):
// the firmware core with the digital twin compiled in as its motors and
// sensors, MAVLink v2 on UART0 (bridged to the host by QEMU's -serial). No
// storage card: the image runs like `ugv-firmware --no-storage` (no logging,
// the calibration kept in memory). docs/firmware.md, "Emulated board".

#include <cstdio>

#include "../common/board.h"
#include "../common/mcu_hal.h"
#include "../common/runtime.h"
#include "board_mps2.h"
#include "ugv/firmware/ram_storage.h"
#include "ugv/firmware/twin_devices.h"

namespace {

using namespace ugv;

mcu::McuClock g_clock;
mcu::Scheduler g_scheduler;
mcu::McuPlatform g_platform(g_scheduler);
firmware::RamStorage g_storage;

// The plant integrates right before the firmware samples it, in its own task,
// so the sensing step's cycles are the firmware's alone.
void TwinStep(void* world, std::int64_t) { static_cast<firmware::TwinWorld*>(world)->Advance(); }

}  // namespace

int main() {
  mcu::BoardInit();
  mcu::StartTimeBase();
  static firmware::TwinWorld world(TwinParams{}, 1, g_clock);
  static firmware::TwinPwm pwm(world);
  static firmware::TwinEncoders encoders(world);
  static firmware::TwinImu imu(world);
  static firmware::TwinMagnetometer mag(world);
  static firmware::TwinTruthSource truth(world);
  firmware::Hal hal;
  hal.clock = &g_clock;
  hal.pwm = &pwm;
  hal.encoders = &encoders;
  hal.imu = &imu;
  hal.magnetometer = &mag;
  hal.storage = &g_storage;
  hal.socket = &mcu::mps2::MavlinkSocket();
  hal.platform = &g_platform;
  hal.truth = &truth;
  firmware::FirmwareOptions options;
  options.storage_enabled = false;
  options.logger_enabled = false;
  std::printf("ugv-firmware (mps2-an386, simulation in hardware): MAVLink on UART0, storage off\n");
  // The plant first; the lowest priority prints every task's step times every 2 s
  // (under QEMU -icount: instruction counts, docs/firmware.md "Footprint and timing").
  const mcu::ExtraTask extra[] = {{"twin", 10000, 90, &TwinStep, &world},
                                  {"report", 2000000, 1, &mcu::ReportTaskStats, &g_scheduler}};
  // Emulation measures each task's stack depth too (docs/firmware.md, "Footprint and timing").
  g_scheduler.EnableStackProbe(true);
  mcu::RunFirmwareImage(hal, options, g_scheduler, extra, 2);
}
