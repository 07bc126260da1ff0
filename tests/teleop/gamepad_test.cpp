// The gamepad without hardware (docs/firmware.md, "Driving with a gamepad"): the
// mapping (shaping, inversion, buttons, the bundled files and their choice, the
// errors), the evemu-format reader on recorded streams, the driver's states
// (arming, centring, removal -> zero at once and the stop sequence, re-arming
// after hot-plug), Joy messages, and a uinput virtual pad where the kernel has one.

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <libevdev/libevdev-uinput.h>
#include <libevdev/libevdev.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <thread>

#include "process.h"
#include "ugv/core/error.h"
#include "ugv/teleop/evdev_source.h"
#include "ugv/teleop/gamepad_driver.h"
#include "ugv/teleop/pad_link.h"

namespace ugv::teleop {
namespace {

using teleop_test::ScratchDir;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

const std::string kData = std::string(UGV_SOURCE_DIR) + "/tests/teleop/data/";

// ---- shaping ----

TEST(GamepadShape, DeadBandExpoAndLimit) {
  EXPECT_EQ(ShapeAxis(0.05, 0.1, 0.3, 1.0), 0.0);
  EXPECT_EQ(ShapeAxis(-0.1, 0.1, 0.3, 1.0), 0.0);
  EXPECT_NEAR(ShapeAxis(0.1 + 1e-9, 0.1, 0.3, 1.0), 0.0, 1e-8) << "continuous at the edge";
  EXPECT_NEAR(ShapeAxis(1.0, 0.1, 0.3, 1.0), 1.0, 1e-12);
  EXPECT_NEAR(ShapeAxis(-1.0, 0.1, 0.3, 0.6), -0.6, 1e-12) << "the limit at full stick";
  // Halfway past the dead band: u = 0.5, (1 - e) u + e u^3 = 0.35 + 0.0375.
  EXPECT_NEAR(ShapeAxis(0.55, 0.1, 0.3, 1.0), 0.3875, 1e-12);
  EXPECT_NEAR(ShapeAxis(0.55, 0.1, 0.0, 1.0), 0.5, 1e-12) << "expo 0 is linear";
  EXPECT_NEAR(ShapeAxis(0.55, 0.1, 1.0, 1.0), 0.125, 1e-12) << "expo 1 is cubic";
  EXPECT_EQ(ShapeAxis(NAN, 0.1, 0.3, 1.0), 0.0);
  EXPECT_NEAR(ShapeAxis(1.5, 0.1, 0.3, 1.0), 1.0, 1e-12) << "clamped";
}

TEST(GamepadShape, InversionAndLimitsPerAxis) {
  GamepadMap m;
  m.forward = {1, true};
  m.turn = {3, false};
  m.dead_band = 0.0;
  m.expo = 0.0;
  m.speed_limit = 0.5;
  m.turn_limit = 0.25;
  EXPECT_EQ(m.Shape(-1.0, 1.0), (Stick{500, 250})) << "evdev 'up' is negative: inverted";
  EXPECT_EQ(m.Shape(1.0, -1.0), (Stick{-500, -250}));
  EXPECT_EQ(m.Shape(0.0, 0.0), Stick{});
}

TEST(GamepadShape, StickToPwmIsTheFirmwaresMix) {
  EXPECT_EQ(StickToPwm({1000, 0}), (std::pair<double, double>{12000.0, 12000.0}));
  EXPECT_EQ(StickToPwm({0, 500}), (std::pair<double, double>{6000.0, -6000.0}));
  // |x| + |r| > 1000: both scaled down together (1000 + 1000 -> 0.5 + 0.5).
  EXPECT_EQ(StickToPwm({1000, 1000}), (std::pair<double, double>{12000.0, 0.0}));
}

// ---- mapping files ----

TEST(GamepadMapFile, BundledMapsLoadAndAreChosenByDevice) {
  const std::vector<GamepadMap> maps = BundledGamepadMaps();
  ASSERT_EQ(maps.size(), 3u);
  EXPECT_EQ(ChooseGamepadMap({"Microsoft X-Box 360 pad", 0x045e, 0x028e}).name, "xbox");
  EXPECT_EQ(ChooseGamepadMap({"Generic X-Box pad", 0x0e6f, 0x0213}).name, "xbox") << "by name";
  EXPECT_EQ(
      ChooseGamepadMap({"Sony Interactive Entertainment Wireless Controller", 0x054c, 0x09cc}).name,
      "dualshock");
  EXPECT_EQ(ChooseGamepadMap({"DualSense Wireless Controller", 0x054c, 0x0ce6}).name, "dualshock");
  EXPECT_EQ(ChooseGamepadMap({"USB Gamepad", 0x0079, 0x0011}).name, "generic");
  const GamepadMap x = maps[0];
  EXPECT_EQ(x.forward.code, ABS_Y);
  EXPECT_TRUE(x.forward.invert);
  EXPECT_EQ(x.turn.code, ABS_RX);
  EXPECT_EQ(x.arm_button, BTN_START);
  EXPECT_EQ(x.stop_button, BTN_EAST);
  EXPECT_EQ(x.ButtonFor(BTN_MODE), PadButton::kMode);
  EXPECT_FALSE(x.ButtonFor(BTN_SOUTH).has_value());
  const GamepadMap joy = LoadGamepadMap(BundledGamepadMapDir() + "/joy_xbox.yaml");
  EXPECT_EQ(joy.forward.code, 1);
  EXPECT_EQ(joy.arm_button, 7);
}

std::string WriteMap(const std::string& body) {
  const fs::path p = ScratchDir("map") / "pad.yaml";
  std::ofstream(p) << body;
  return p.string();
}

std::string MapError(const std::string& body) {
  try {
    LoadGamepadMap(WriteMap(body));
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

constexpr const char* kAxes =
    "name: t\nforward: {axis: ABS_Y, invert: true}\nturn: {axis: ABS_RX}\n";
constexpr const char* kButtons = "buttons: {arm: BTN_START, disarm: BTN_SELECT, stop: BTN_EAST}\n";

TEST(GamepadMapFile, ErrorsNameTheKeyAndLine) {
  EXPECT_EQ(MapError(std::string(kAxes) + kButtons + "expo: 0.5\n"), "(no error)");
  EXPECT_THAT(MapError(std::string(kAxes) + kButtons + "dead_band: 0.95\n"),
              HasSubstr("pad.yaml (line 5): 'dead_band': 0.95 is out of [0..0.9]"));
  EXPECT_THAT(MapError(std::string(kAxes) + kButtons + "speed_limit: 0\n"),
              HasSubstr("(line 5): 'speed_limit': 0 is out of (0..1]"));
  EXPECT_THAT(
      MapError("name: t\nforward: {axis: ABS_Q}\nturn: {axis: ABS_RX}\n" + std::string(kButtons)),
      HasSubstr("pad.yaml: forward (line 2): 'axis': 'ABS_Q' is no evdev axis name"));
  EXPECT_THAT(MapError(std::string(kAxes) +
                       "buttons: {arm: BTN_START, disarm: BTN_START, stop: BTN_EAST}\n"),
              HasSubstr("pad.yaml: buttons (line 4): 'disarm': the same button as 'arm'"));
  EXPECT_THAT(MapError(std::string(kAxes) + kButtons + "expo_curve: 1\n"),
              HasSubstr("(line 5): unknown key 'expo_curve'"));
  EXPECT_THAT(MapError(std::string(kAxes) + "buttons: {arm: BTN_START, stop: BTN_EAST}\n"),
              HasSubstr("pad.yaml: buttons: missing key 'disarm'"));
  EXPECT_THAT(MapError("name: t\nforward: {axis: 1}\nturn: {axis: 1}\n" + std::string(kButtons)),
              HasSubstr("(line 3): 'turn': the same axis as 'forward'"));
  EXPECT_THAT(MapError(std::string(kAxes) + kButtons + "match: [{product: 0x28e, nmae: x}]\n"),
              HasSubstr("match[0] (line 5): unknown key 'nmae'"));
}

// ---- recorded streams ----

TEST(GamepadRecording, ParsesEvemuRecordFiles) {
  const RecordedEventSource s(kData + "xbox_drive.evemu");
  EXPECT_EQ(s.device().id.name, "Microsoft X-Box 360 pad");
  EXPECT_EQ(s.device().id.vendor, 0x045e);
  EXPECT_EQ(s.device().id.product, 0x028e);
  ASSERT_EQ(s.device().axes.size(), 6u);
  EXPECT_EQ(s.device().axes.at(ABS_Z).maximum, 255);
  EXPECT_EQ(s.size(), 15u);
}

std::string ParseError(const std::string& text) {
  GamepadDevice d;
  std::vector<InputEvent> e;
  try {
    ParseEvemu(text, "pad.evemu", &d, &e);
  } catch (const InputError& x) {
    return x.what();
  }
  return "(no error)";
}

TEST(GamepadRecording, MalformedLinesNameFileAndLine) {
  EXPECT_EQ(ParseError("N: pad\nE: 0.1 0001 013b 1\n"), "(no error)");
  EXPECT_EQ(ParseError("N: pad\nE: 0.1 0001 013b\n"),
            "pad.evemu:2: expected 'E: SECONDS TYPE(hex) CODE(hex) VALUE'");
  EXPECT_EQ(ParseError("N: pad\nA: 01 10 -10 0 0 0\n"),
            "pad.evemu:2: axis 0x1: max -10 is not above min 10");
  EXPECT_EQ(ParseError("N: pad\nE: 0.5 0001 013b 1\nE: 0.4 0001 013b 0\n"),
            "pad.evemu:3: time 0.4 s goes back (previous event at 0.5 s)");
  EXPECT_EQ(ParseError("E: 0.5 0001 013b 1\n"),
            "pad.evemu: no 'N: NAME' line (not an evemu-record file?)");
  EXPECT_EQ(ParseError("N: pad\nhello\n"),
            "pad.evemu:2: expected an evemu line 'N:', 'I:', 'A:', 'E:', ...");
  EXPECT_EQ(ParseError("N: pad\nI: 0003 zz 028e 0114\n"),
            "pad.evemu:2: expected 'I: BUS VENDOR PRODUCT VERSION' (hex)");
}

TEST(GamepadReader, NormalisesByTheAxisRangeAndCountsPresses) {
  EXPECT_NEAR(NormaliseAxis(-32768, {-32768, 32767}), -1.0, 1e-12);
  EXPECT_NEAR(NormaliseAxis(32767, {-32768, 32767}), 1.0, 1e-12);
  EXPECT_NEAR(NormaliseAxis(0, {-32768, 32767}), 0.0, 1e-4);
  EXPECT_NEAR(NormaliseAxis(255, {0, 255}), 1.0, 1e-12);
  EXPECT_NEAR(NormaliseAxis(64, {0, 128}), 0.0, 1e-12);
  GamepadDevice d;
  d.axes[ABS_Y] = {-32768, 32767};
  d.initial[ABS_Y] = 32767;  // held down when opened: that is the state, not 0
  GamepadReader r(d);
  EXPECT_NEAR(r.Axis(ABS_Y), 1.0, 1e-12);
  r.Apply({0.0, EV_ABS, ABS_Y, -16384});
  EXPECT_NEAR(r.Axis(ABS_Y), -0.5, 1e-4);
  EXPECT_EQ(r.Axis(ABS_RX), 0.0) << "an axis the device lacks";
  r.Apply({0.0, EV_KEY, BTN_START, 1});
  r.Apply({0.0, EV_KEY, BTN_START, 2});  // autorepeat: no new press
  r.Apply({0.0, EV_KEY, BTN_START, 0});
  r.Apply({0.0, EV_KEY, BTN_EAST, 1});
  EXPECT_EQ(r.TakePresses(), (std::vector<int>{BTN_START, BTN_EAST}));
  EXPECT_TRUE(r.TakePresses().empty());
  EXPECT_TRUE(r.Held(BTN_EAST));
}

TEST(GamepadRecording, ReplaysInRealTimeThroughThePadLinkAndEndsAsARemoval) {
  std::vector<std::string> notes;
  PadOptions o;
  o.events_file = kData + "xbox_removed.evemu";
  PadLink pad(o, [&](const std::string& n) { notes.push_back(n); });
  ASSERT_TRUE(pad.present());
  EXPECT_EQ(pad.map()->name, "xbox");
  const auto start = std::chrono::steady_clock::now();
  std::vector<PadButton> presses;
  Stick max_stick;
  PadFrame f;
  for (int i = 0; i < 400 && !pad.finished(); ++i) {
    f = pad.Poll(0.02);
    presses.insert(presses.end(), f.presses.begin(), f.presses.end());
    if (f.stick.throttle > max_stick.throttle) max_stick = f.stick;
  }
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_TRUE(pad.finished());
  EXPECT_FALSE(f.present) << "the last frame says the pad is gone";
  EXPECT_EQ(f.stick, Stick{});
  EXPECT_EQ(pad.removals(), 1);
  EXPECT_EQ(presses, std::vector<PadButton>{PadButton::kArm});
  EXPECT_EQ(max_stick, (Stick{1000, 0})) << "full stick forward";
  // The recording lasts 3.0 s; 0.1 s for a busy machine.
  EXPECT_NEAR(elapsed_s, 3.0, 0.1);
  EXPECT_THAT(notes.back(), HasSubstr("xbox_removed.evemu ended"));
}

TEST(GamepadRecording, ADeviceAndARecordingTogetherIsAnError) {
  PadOptions o;
  o.events_file = kData + "xbox_removed.evemu";
  o.device = "/dev/input/event0";
  EXPECT_THROW(PadLink(o, [](const std::string&) {}), InputError);
  PadOptions missing;
  missing.events_file = "/nonexistent.evemu";
  try {
    PadLink(missing, [](const std::string&) {});
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent.evemu: cannot open the gamepad recording");
  }
}

// ---- the driver ----

class FakeTarget : public DriveTarget {
 public:
  void Engage() override {
    log.push_back("engage");
    if (refuse) throw std::runtime_error("arming refused: no");
  }
  bool Disengage() override {
    log.push_back("disengage");
    return true;
  }
  void SetStick(Stick s) override {
    log.push_back("stick " + std::to_string(s.throttle) + "," + std::to_string(s.steer));
  }
  bool SelectAuto(bool a) override {
    log.push_back(a ? "auto" : "manual");
    return true;
  }
  std::vector<std::string> log;
  bool refuse = false;
};

PadFrame Frame(Stick s, std::vector<PadButton> presses = {}) {
  PadFrame f;
  f.present = true;
  f.stick = s;
  f.presses = std::move(presses);
  return f;
}

TEST(GamepadDriver, ArmsCentresDrivesAndStopsWhenThePadGoes) {
  FakeTarget t;
  GamepadDriver d(t, [](const std::string&) {});
  d.Update(Frame({600, 0}));
  EXPECT_EQ(d.state(), DriveState::kDisarmed);
  EXPECT_TRUE(t.log.empty()) << "nothing is sent before arming";
  d.Update(Frame({600, 0}, {PadButton::kArm}));
  EXPECT_EQ(d.state(), DriveState::kManual);
  EXPECT_TRUE(d.centring());
  d.Update(Frame({600, 0}));  // still held from before arming: not sent
  EXPECT_EQ(t.log, std::vector<std::string>{"engage"});
  d.Update(Frame({}));
  d.Update(Frame({400, -100}));
  EXPECT_FALSE(d.centring());
  d.Update(PadFrame{});  // removed
  EXPECT_EQ(d.state(), DriveState::kNoPad);
  EXPECT_EQ(t.log, (std::vector<std::string>{"engage", "stick 400,-100", "stick 0,0", "disengage"}))
      << "zero at once, then the stop sequence";
  // Back again: disarmed, the stick is not sent until armed and centred.
  d.Update(Frame({700, 0}));
  EXPECT_EQ(d.state(), DriveState::kDisarmed);
  d.Update(Frame({700, 0}, {PadButton::kArm}));
  d.Update(Frame({700, 0}));
  EXPECT_EQ(t.log.back(), "engage");
  EXPECT_EQ(d.engagements(), 2);
  EXPECT_EQ(d.removals_while_engaged(), 1);
}

TEST(GamepadDriver, RefusedArmingStaysDisarmedAndModeAndStopButtonsWork) {
  FakeTarget t;
  std::vector<std::string> notes;
  GamepadDriver d(t, [&](const std::string& n) { notes.push_back(n); });
  t.refuse = true;
  d.Update(Frame({}, {PadButton::kArm}));
  EXPECT_EQ(d.state(), DriveState::kDisarmed);
  EXPECT_EQ(notes.back(), "arming failed: arming refused: no");
  t.refuse = false;
  d.Update(Frame({}, {PadButton::kArm}));
  d.Update(Frame({300, 0}));
  d.Update(Frame({300, 0}, {PadButton::kMode}));
  EXPECT_EQ(d.state(), DriveState::kAuto);
  d.Update(Frame({500, 0}));  // in auto the stick is not sent
  d.Update(Frame({500, 0}, {PadButton::kMode}));
  EXPECT_EQ(d.state(), DriveState::kManual);
  EXPECT_TRUE(d.centring()) << "back from auto: centre first";
  d.Update(Frame({500, 0}, {PadButton::kDisarm}));
  EXPECT_EQ(d.state(), DriveState::kDisarmed);
  d.Update(Frame({}, {PadButton::kStop}));
  EXPECT_EQ(d.state(), DriveState::kQuit);
  EXPECT_EQ(t.log, (std::vector<std::string>{"engage", "engage", "stick 300,0", "stick 0,0", "auto",
                                             "manual", "stick 0,0", "disengage"}));
}

// ---- sensor_msgs/Joy ----

TEST(GamepadJoy, IndicesEdgesAndShortArrays) {
  JoyFrames joy(LoadGamepadMap(BundledGamepadMapDir() + "/joy_xbox.yaml"));
  // joy: up = +1 on axes[1]; right = -1 on axes[3] (turn inverted in the mapping).
  PadFrame f = joy.Update({0.f, 1.f, 0.f, -1.f, 0.f, 0.f}, {0, 0, 0, 0, 0, 0, 0, 1});
  EXPECT_EQ(f.stick, (Stick{1000, 700}));
  EXPECT_EQ(f.presses, std::vector<PadButton>{PadButton::kArm});
  f = joy.Update({0.f, 1.f, 0.f, -1.f, 0.f, 0.f}, {0, 0, 0, 0, 0, 0, 0, 1});
  EXPECT_TRUE(f.presses.empty()) << "held, not pressed again";
  f = joy.Update({0.f}, {0, 1});
  EXPECT_EQ(f.stick, Stick{}) << "missing axes read as 0";
  EXPECT_EQ(f.presses, std::vector<PadButton>{PadButton::kStop});
}

// ---- a virtual device (uinput) ----

TEST(GamepadUinput, AVirtualPadIsFoundReadAndItsRemovalSeen) {
  const int fd = ::open("/dev/uinput", O_RDWR | O_CLOEXEC);
  if (fd < 0) GTEST_SKIP() << "/dev/uinput is not available: " << std::strerror(errno);
  libevdev* proto = libevdev_new();
  libevdev_set_name(proto, "ugv test pad");
  libevdev_set_id_vendor(proto, 0x045e);
  libevdev_set_id_product(proto, 0x028e);
  input_absinfo abs{0, -32768, 32767, 16, 128, 0};
  for (unsigned code : {ABS_X, ABS_Y, ABS_RX, ABS_RY})
    libevdev_enable_event_code(proto, EV_ABS, code, &abs);
  for (unsigned code : {BTN_SOUTH, BTN_EAST, BTN_START, BTN_SELECT, BTN_MODE})
    libevdev_enable_event_code(proto, EV_KEY, code, nullptr);
  libevdev_uinput* ui = nullptr;
  const int rc = libevdev_uinput_create_from_device(proto, fd, &ui);
  libevdev_free(proto);
  if (rc != 0) {
    ::close(fd);
    GTEST_SKIP() << "uinput refused a device: " << std::strerror(-rc);
  }
  const std::string node = libevdev_uinput_get_devnode(ui) ? libevdev_uinput_get_devnode(ui) : "";
  ASSERT_TRUE(teleop_test::WaitUntil([&] { return HasGamepadCapabilities(node); }, 2.0)) << node;
  PadOptions o;
  o.device = node;
  PadLink pad(o, [](const std::string&) {});
  ASSERT_TRUE(pad.present());
  EXPECT_EQ(pad.map()->name, "xbox");
  libevdev_uinput_write_event(ui, EV_KEY, BTN_START, 1);
  libevdev_uinput_write_event(ui, EV_ABS, ABS_Y, -32768);
  libevdev_uinput_write_event(ui, EV_SYN, SYN_REPORT, 0);
  PadFrame f;
  for (int i = 0; i < 50 && f.presses.empty(); ++i) f = pad.Poll(0.02);
  EXPECT_EQ(f.presses, std::vector<PadButton>{PadButton::kArm});
  EXPECT_EQ(f.stick.throttle, 1000);
  libevdev_uinput_destroy(ui);  // unplugged
  ::close(fd);
  for (int i = 0; i < 50 && pad.present(); ++i) f = pad.Poll(0.02);
  EXPECT_FALSE(f.present);
  EXPECT_FALSE(pad.finished()) << "a device may come back";
}

}  // namespace
}  // namespace ugv::teleop
