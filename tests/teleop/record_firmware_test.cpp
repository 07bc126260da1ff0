// `ugv record --firmware` end to end: the real `ugv` recording the protocol through
// the real `ugv-firmware` on the twin, compared with `ugv record` on the twin
// directly (the same commands; the wheel speeds agree within the twins' noise), and
// the firmware's own logs of that drive imported with `ugv import firmware-logs`.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "process.h"
#include "ugv/sysid/data/manifest.h"

namespace ugv::teleop_test {
namespace {

using ::testing::HasSubstr;

std::string Ugv() { return std::string(UGV_BIN_DIR) + "/ugv"; }

TEST(RecordThroughFirmware, ShortProtocolMatchesTheTwinRecordingAndTheLogsImport) {
  const fs::path dir = ScratchDir("record_fw");
  WriteTwinCalibration(dir / "storage");
  const int fw_port = FreeUdpPort(), gcs_port = FreeUdpPort();
  FirmwareProcess fw(dir, fw_port, gcs_port);
  ASSERT_TRUE(fw.child.started());
  // Two experiments of 60 samples (6 s each at Ts = 0.1 s): a constant-PWM and a joystick one.
  Child rec({Ugv(), "record", "--firmware", "--udp-local", "127.0.0.1:" + std::to_string(gcs_port),
             "--udp-remote", "127.0.0.1:" + std::to_string(fw_port), "--samples", "60",
             "--experiments", "1,0,1,0", "--out", (dir / "fw").string()},
            dir / "rec.out", dir / "rec.err", "/dev/null");
  ASSERT_EQ(rec.Wait(60.0), 0) << Slurp(dir / "rec.err");
  const std::string summary = Slurp(dir / "rec.out");
  EXPECT_THAT(summary, HasSubstr("recorded 2 of 2 experiments through the firmware"));
  std::printf("[ measured ] %s", summary.c_str());
  Child twin({Ugv(), "record", "--samples", "60", "--experiments", "1,0,1,0", "--out",
              (dir / "twin").string()},
             dir / "twin.out", dir / "twin.err", "/dev/null");
  ASSERT_EQ(twin.Wait(30.0), 0) << Slurp(dir / "twin.err");

  const RoleSplit a = LoadManifestData((dir / "fw" / "dataset.yaml").string());
  const RoleSplit b = LoadManifestData((dir / "twin" / "dataset.yaml").string());
  ASSERT_EQ(a.estimation.experiments().size(), 2u);
  ASSERT_EQ(b.estimation.experiments().size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const Experiment& x = a.estimation.experiments()[i];
    const Experiment& y = b.estimation.experiments()[i];
    EXPECT_EQ(x.name, y.name);
    ASSERT_EQ(x.samples(), y.samples());
    // The same commands, sample for sample.
    EXPECT_EQ((x.u - y.u).cwiseAbs().maxCoeff(), 0.0) << x.name;
    // The wheel speeds: the same twin driven in real time against the twin stepped
    // exactly. Each command is stamped for its slot's start and applied then by the
    // firmware, so what is left is the encoders' quantisation (a count more or less
    // in a row: 0.17 rad/s): measured 3.5 % of the RMS on the slow constant-PWM
    // experiment, 1.1 % on the joystick one. A slot the host misses (more than one
    // Ts late) is recorded again; within 20 %: a wrong sign, unit, side or a
    // command shifted by a sample fails.
    const double rms = std::sqrt(y.y.squaredNorm() / static_cast<double>(y.y.size()));
    const double diff = std::sqrt((x.y - y.y).squaredNorm() / static_cast<double>(y.y.size()));
    std::printf(
        "[ measured ] %s: wheel speed RMS %.3f rad/s, firmware vs direct RMS difference %.3f "
        "rad/s\n",
        x.name.c_str(), rms, diff);
    EXPECT_GT(rms, 0.3) << x.name << ": the robot moved";
    EXPECT_LT(diff, 0.20 * rms) << x.name;
  }
  // The firmware is left safe and disarmed; its own logs of the drive import.
  ASSERT_EQ(fw.Stop(), 0);
  Child imp({Ugv(), "import", "firmware-logs", (dir / "storage").string(), "--out",
             (dir / "logs").string()},
            dir / "imp.out", dir / "imp.err", "/dev/null");
  ASSERT_EQ(imp.Wait(30.0), 0) << Slurp(dir / "imp.err");
  const Manifest m = LoadManifest((dir / "logs" / "dataset.yaml").string());
  ASSERT_GE(m.experiments.size(), 1u);
  EXPECT_EQ(m.experiments[0].kind, "firmware-auto");
  // Both experiments and the stop between them were one stretch in SYS_RUN_AUTO: >= 12 s.
  const RoleSplit logs = LoadManifestData((dir / "logs" / "dataset.yaml").string());
  EXPECT_GE(logs.estimation.experiments().front().samples(), 120);
}

// A human-driven experiment (a recorded pad stream) through the firmware beside a
// planned constant-PWM one: marked kind 'gamepad' in the manifest, its commands are
// the stick mixed as in manual mode, and the dataset identifies as a whole.
TEST(RecordThroughFirmware, AGamepadExperimentIsRecordedMarkedAndIdentifies) {
  const fs::path dir = ScratchDir("record_gamepad");
  WriteTwinCalibration(dir / "storage");
  const int fw_port = FreeUdpPort(), gcs_port = FreeUdpPort();
  FirmwareProcess fw(dir, fw_port, gcs_port);
  ASSERT_TRUE(fw.child.started());
  Child rec({Ugv(), "record", "--firmware", "--udp-local", "127.0.0.1:" + std::to_string(gcs_port),
             "--udp-remote", "127.0.0.1:" + std::to_string(fw_port), "--samples", "40",
             "--experiments", "1,0,1,0", "--gamepad-events",
             std::string(UGV_SOURCE_DIR) + "/tests/teleop/data/xbox_record.evemu", "--out",
             (dir / "fw").string()},
            dir / "rec.out", dir / "rec.err", "/dev/null");
  ASSERT_EQ(rec.Wait(60.0), 0) << Slurp(dir / "rec.err");
  EXPECT_THAT(Slurp(dir / "rec.out"),
              HasSubstr("recorded 2 of 2 experiments through the firmware"));
  const Manifest m = LoadManifest((dir / "fw" / "dataset.yaml").string());
  ASSERT_EQ(m.experiments.size(), 2u);
  EXPECT_EQ(m.experiments[0].kind, "constant-pwm");
  EXPECT_EQ(m.experiments[1].name, "gamepad_01");
  EXPECT_EQ(m.experiments[1].kind, "gamepad");
  EXPECT_THAT(Slurp(dir / "fw" / "dataset.yaml"),
              HasSubstr("gamepad: \"Microsoft X-Box 360 pad\""));
  const RoleSplit data = LoadManifestData((dir / "fw" / "dataset.yaml").string());
  const Experiment& pad = data.estimation.experiments()[1];
  ASSERT_EQ(pad.samples(), 40);
  // Row 10 (1.0 s): full forward since 0.8 s -> PWM 12000 on both tracks; row 17
  // (1.7 s): right on ABS_RX -> the left track faster; reverse at 3.0 s.
  EXPECT_EQ(pad.u(10, 0), 12000.0);
  EXPECT_EQ(pad.u(10, 1), 12000.0);
  EXPECT_GT(pad.u(17, 0), pad.u(17, 1));
  EXPECT_LT(pad.u(33, 0), 0.0);
  EXPECT_GT(pad.y.col(0).cwiseAbs().maxCoeff(), 1.0) << "the tracks turned (rad/s)";
  ASSERT_EQ(fw.Stop(), 0);
  // The whole dataset, the person's drive with the planned one, identifies.
  Child id({Ugv(), "identify", "--data", (dir / "fw" / "dataset.yaml").string(), "--model", "arx",
            "--out", (dir / "model.json").string(), "--json"},
           dir / "id.out", dir / "id.err", "/dev/null");
  ASSERT_EQ(id.Wait(60.0), 0) << Slurp(dir / "id.err");
  EXPECT_TRUE(fs::exists(dir / "model.json"));
  const auto report = nlohmann::json::parse(Slurp(dir / "id.out"));
  // Both experiments are fitted: 2 x 40 rows less the first max-lag rows of each (the
  // orders are chosen from the data, whose gamepad rows follow the replay's timing), so
  // more rows than one experiment has.
  const int rows = report["estimation"]["samples"];
  EXPECT_GT(rows, 40);
  EXPECT_LE(rows, 78);
  for (const auto& out : report["estimation"]["outputs"]) {
    const double fit = out["fit_simulation_pct"];
    std::printf("[ measured ] %s: simulation fit %.1f %%\n", out["name"].get<std::string>().c_str(),
                fit);
    // Measured 78.6-78.9 % and 82.9-84.9 % (ARX 1/1/1 chosen): a wrong sign, unit or a command
    // shifted by a slot in the gamepad rows falls far below half.
    EXPECT_GT(fit, 60.0) << out["name"];
  }
}

TEST(RecordThroughFirmware, NoFirmwareIsAOneLineErrorAndNothingIsWritten) {
  const fs::path dir = ScratchDir("record_nofw");
  const int fw_port = FreeUdpPort(), gcs_port = FreeUdpPort();
  Child rec({Ugv(), "record", "--firmware", "--connect-timeout", "0.5", "--udp-local",
             "127.0.0.1:" + std::to_string(gcs_port), "--udp-remote",
             "127.0.0.1:" + std::to_string(fw_port), "--out", (dir / "fw").string()},
            dir / "rec.out", dir / "rec.err", "/dev/null");
  EXPECT_EQ(rec.Wait(20.0), 1);
  const std::string err = Slurp(dir / "rec.err");
  EXPECT_THAT(err, HasSubstr("ugv record: error: no HEARTBEAT from the firmware"));
  EXPECT_THAT(err, HasSubstr("is ugv-firmware running"));
  EXPECT_FALSE(fs::exists(dir / "fw" / "dataset.yaml"));
}

}  // namespace
}  // namespace ugv::teleop_test
