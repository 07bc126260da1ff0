// Fuzz target: the gamepad's readers of untrusted files (src/ugv/teleop): an
// evemu-record recording (ParseEvemu) replayed through the reader and a mapping,
// and the same bytes as a mapping YAML (LoadGamepadMap). Bad input must be an
// InputError; a stick from any recording stays within ±1000.

#include <linux/input.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fuzz_util.h"
#include "ugv/teleop/gamepad_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  ugv::teleop::GamepadDevice device;
  std::vector<ugv::teleop::InputEvent> events;
  if (ugv::fuzz::Expect("ParseEvemu",
                        [&] { ugv::teleop::ParseEvemu(text, "fuzz.evemu", &device, &events); })) {
    ugv::teleop::GamepadMap map;
    map.forward = {ABS_Y, true};
    map.turn = {ABS_RX, false};
    map.arm_button = BTN_START;
    map.stop_button = BTN_EAST;
    ugv::teleop::GamepadReader reader(device);
    for (const auto& e : events) {
      reader.Apply(e);
      const ugv::teleop::PadFrame f = ugv::teleop::MakeFrame(reader, map);
      if (std::abs(f.stick.throttle) > 1000 || std::abs(f.stick.steer) > 1000) __builtin_trap();
    }
  }
  const std::string path = ugv::fuzz::WriteScratch("gamepad.yaml", data, size);
  ugv::fuzz::Expect("LoadGamepadMap", [&] { (void)ugv::teleop::LoadGamepadMap(path); });
  return 0;
}
