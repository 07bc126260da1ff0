// Datasets from the firmware's own logs (sysid/firmware_logs.h): generated logs
// with a mode change, a gap, a restart, a short stretch and a last line cut short
// (the firmware killed mid-write); the resampling convention checked number by number.

#include "ugv/sysid/data/firmware_logs.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

#include "ugv/core/error.h"
#include "ugv/sysid/data/firmware_log_format.h"
#include "ugv/sysid/data/manifest.h"

namespace ugv {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// The firmware's headers (the logger writes the same: firmware_log_format.h).
constexpr const char* kSensorHeader = kFirmwareSensorLogHeader;
constexpr const char* kActuationHeader = kFirmwareActuationLogHeader;

struct Phase {
  double from_s, to_s;  ///< [from, to) at 100 Hz
  const char* state;
  int armed;
  double left_us, right_us;
};

class FirmwareLogs : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ("ugv_fwlogs_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  // Wheel speeds: left 10 t, right -5 t (so an interval mean is checkable).
  static double Left(double t) { return 10.0 * t; }
  static double Right(double t) { return -5.0 * t; }
  // Logs at 100 Hz over the phases (sensors everywhere except in `sensor_gaps`).
  void WriteLogs(const std::string& index, const std::vector<Phase>& phases,
                 const std::vector<std::pair<double, double>>& sensor_gaps = {},
                 const std::string& act_tail = "") {
    std::ofstream sensors(dir_ / ("sensors_" + index + ".csv")),
        act(dir_ / ("actuation_" + index + ".csv"));
    sensors << kSensorHeader;
    act << kActuationHeader;
    for (const Phase& p : phases) {
      for (long k = std::lround(p.from_s * 100); k < std::lround(p.to_s * 100); ++k) {
        const double t = static_cast<double>(k) / 100.0;
        bool gap = false;
        for (const auto& g : sensor_gaps) gap |= t >= g.first && t < g.second;
        if (!gap)
          sensors << fmt::format("{:.6f},0,0,{:.5f},{:.5f},0,0,0,0,0,9.81,20,0,-40,0,7,0,0,0,0,0\n",
                                 t, Left(t), Right(t));
        if (p.state != nullptr)
          act << fmt::format("{:.6f},{:.1f},{:.1f},{},{}\n", t, p.left_us, p.right_us, p.state,
                             p.armed);
      }
    }
    act << act_tail;
  }
  std::string dir() const { return dir_.string(); }
  template <typename F>
  static std::string ErrorOf(F f) {
    try {
      f();
    } catch (const InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no InputError";
    return {};
  }

  fs::path dir_;
};

TEST_F(FirmwareLogs, DrivenStretchesBecomeExperimentsResampledAsUgvRecordWrites) {
  WriteLogs("0001",
            {{1.0, 2.0, "SYS_SAFE", 0, 0, 0},
             {2.0, 8.0, "SYS_RUN_AUTO", 1, 3000, 3500},
             {8.0, 9.0, nullptr, 0, 0, 0},  // a 1 s hole in the actuation log
             {9.0, 12.0, "SYS_RUN_AUTO", 1, -4000, 4000},
             {12.0, 16.0, "SYS_RUN_MANUAL", 1, -2000, 2000},  // a mode change without a gap
             {16.0, 17.0, "SYS_SAFE", 0, 0, 0},
             {17.0, 17.5, "SYS_RUN_AUTO", 1, 5000, 5000},  // too short
             {17.5, 18.0, "SYS_SAFE", 0, 0, 0}},
            {}, "17.990000,0.0,0.0,SYS_SA");  // cut short by a kill -9
  FirmwareLogImportOptions o;
  o.validation_every = 3;
  const FirmwareLogImport r = ImportFirmwareLogs(dir(), o);
  ASSERT_EQ(r.experiments.size(), 3u);
  const auto& a1 = r.experiments[0];
  const auto& a2 = r.experiments[1];
  const auto& m3 = r.experiments[2];
  EXPECT_EQ(a1.name, "auto_01");
  EXPECT_EQ(a2.name, "auto_02");
  EXPECT_EQ(m3.name, "manual_03");
  EXPECT_EQ(m3.mode, "manual");
  // 2.00 .. 7.99 at Ts = 0.1: rows at 2.0, 2.1, ..., 7.9 (60); 9.0 .. 11.9 (30); 12.0 .. 15.9 (40).
  EXPECT_EQ(a1.time_s.size(), 60u);
  EXPECT_EQ(a2.time_s.size(), 30u);
  EXPECT_EQ(m3.time_s.size(), 40u);
  EXPECT_EQ(a1.role, ExperimentRole::kEstimation);
  EXPECT_EQ(m3.role, ExperimentRole::kValidation);  // every 3rd
  for (std::size_t k = 0; k < a1.time_s.size(); ++k) {
    const double t = 2.0 + 0.1 * static_cast<double>(k);
    EXPECT_NEAR(a1.time_s[k], 0.1 * static_cast<double>(k), 1e-12);
    EXPECT_NEAR(a1.firmware_time_s[k], t, 1e-9);
    EXPECT_EQ(a1.pwm_left_us[k], 3000.0);
    EXPECT_EQ(a1.pwm_right_us[k], 3500.0);
    // The mean over (t - 0.1, t] of samples at t - 0.09, ..., t: 10 (t - 0.045).
    EXPECT_NEAR(a1.omega_left_rad_s[k], 10.0 * (t - 0.045), 1e-4) << k;
    EXPECT_NEAR(a1.omega_right_rad_s[k], -5.0 * (t - 0.045), 1e-4) << k;
  }
  EXPECT_EQ(m3.pwm_left_us.front(), -2000.0);
  // The notes: the gap, the short stretch, the cut line.
  std::string notes;
  for (const auto& n : r.notes) notes += n + "\n";
  EXPECT_THAT(notes, HasSubstr("gap of 1.010 s in the actuation log"));
  EXPECT_THAT(notes, HasSubstr("0.5 s < the minimum 2.0 s, left out"));
  EXPECT_THAT(notes, HasSubstr("actuation_0001.csv:"));
  EXPECT_THAT(notes, HasSubstr("last line cut short"));
  EXPECT_EQ(r.files, (std::vector<std::string>{"sensors_0001.csv", "actuation_0001.csv"}));
}

TEST_F(FirmwareLogs, ASensorGapARestartAndRoleOverrides) {
  // One AUTO stretch with a 0.5 s hole in the sensor log; then the firmware restarts
  // (time since boot back to 1 s) in a second pair of files and drives again.
  WriteLogs("0001", {{1.0, 6.0, "SYS_RUN_AUTO", 1, 1000, 1000}}, {{3.0, 3.5}});
  WriteLogs("0002", {{1.0, 4.0, "SYS_RUN_AUTO", 1, 2000, 2000}});
  FirmwareLogImportOptions o;
  o.min_duration_s = 1.0;
  o.validation_every = 0;
  o.roles["auto_02"] = ExperimentRole::kValidation;
  const FirmwareLogImport r = ImportFirmwareLogs(dir(), o);
  ASSERT_EQ(r.experiments.size(), 3u);
  // Rows need half an interval of samples: 1.0 has one (the log starts there), 3.0 has
  // nine (2.91 .. 2.99), 3.5 one: the rows are 1.1 .. 3.0 and 3.6 ...
  EXPECT_EQ(r.experiments[0].time_s.size(), 20u);
  EXPECT_NEAR(r.experiments[0].firmware_time_s.front(), 1.1, 1e-9);
  EXPECT_NEAR(r.experiments[0].firmware_time_s.back(), 3.0, 1e-9);
  EXPECT_NEAR(r.experiments[1].firmware_time_s.front(), 3.6, 1e-9);
  EXPECT_EQ(r.experiments[1].role, ExperimentRole::kValidation);
  EXPECT_EQ(r.experiments[2].pwm_left_us.front(), 2000.0);
  EXPECT_NEAR(r.experiments[2].firmware_time_s.front(), 1.1, 1e-9);
  o.roles["nope"] = ExperimentRole::kValidation;
  EXPECT_THAT(
      ErrorOf([&] { ImportFirmwareLogs(dir(), o); }),
      HasSubstr(
          "role for 'nope': no such experiment (the import found: auto_01, auto_02, auto_03)"));
}

TEST_F(FirmwareLogs, AStalledSensorLoopIsBridgedByTheRecordAfterIt) {
  // The sensor loop stalls 0.12 s (records 3.00 .. 3.10 missing): the record at 3.11
  // holds the count difference over (2.99, 3.11], so the rows around it stay exact.
  {
    std::ofstream sensors(dir_ / "sensors_0001.csv"), act(dir_ / "actuation_0001.csv");
    sensors << kSensorHeader;
    act << kActuationHeader;
    for (long k = 100; k < 600; ++k) {
      const double t = static_cast<double>(k) / 100.0;
      if (k < 300 || k > 310)
        sensors << fmt::format("{:.6f},0,0,5.0,-3.0,0,0,0,0,0,9.81,20,0,-40,0,7,0,0,0,0,0\n", t);
      act << fmt::format("{:.6f},1000.0,1000.0,SYS_RUN_AUTO,1\n", t);
    }
  }
  const FirmwareLogImport r = ImportFirmwareLogs(dir());
  ASSERT_EQ(r.experiments.size(), 1u);
  EXPECT_TRUE(r.notes.empty()) << r.notes.front();
  EXPECT_EQ(r.experiments[0].time_s.size(), 49u);  // 1.1 .. 5.9
  for (std::size_t k = 0; k < r.experiments[0].time_s.size(); ++k) {
    EXPECT_NEAR(r.experiments[0].omega_left_rad_s[k], 5.0, 1e-12) << k;
    EXPECT_NEAR(r.experiments[0].omega_right_rad_s[k], -3.0, 1e-12) << k;
  }
}

TEST_F(FirmwareLogs, TheDatasetLoadsAndKeepsTheFirmwareTime) {
  WriteLogs("0001",
            {{1.0, 5.0, "SYS_RUN_MANUAL", 1, 700, -700}, {5.0, 9.0, "SYS_RUN_AUTO", 1, 900, 900}});
  FirmwareLogImportOptions o;
  o.validation_every = 2;
  const FirmwareLogImport r = ImportFirmwareLogs(dir(), o);
  const std::string out = (dir_ / "dataset").string();
  WriteImportedDataset(out, r, o, dir(), false);
  const RoleSplit data = LoadManifestData(out + "/dataset.yaml");
  ASSERT_EQ(data.estimation.experiments().size(), 1u);
  ASSERT_EQ(data.validation.experiments().size(), 1u);
  EXPECT_EQ(data.estimation.experiments()[0].name, "manual_01");
  EXPECT_EQ(data.estimation.experiments()[0].u.rows(), 39);  // 1.1 .. 4.9
  EXPECT_DOUBLE_EQ(data.estimation.experiments()[0].u(0, 0), 700.0);
  EXPECT_DOUBLE_EQ(data.estimation.experiments()[0].u(0, 1), -700.0);
  std::ifstream csv(out + "/auto_02.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header,
            "time_s,pwm_left_us,pwm_right_us,omega_left_rad_s,omega_right_rad_s,firmware_time_s");
  const Manifest m = LoadManifest(out + "/dataset.yaml");
  EXPECT_EQ(m.experiments[1].kind, "firmware-auto");
  // An existing dataset is not replaced without asking.
  EXPECT_THAT(ErrorOf([&] { WriteImportedDataset(out, r, o, dir(), false); }),
              HasSubstr("a dataset already exists"));
  EXPECT_NO_THROW(WriteImportedDataset(out, r, o, dir(), true));
}

TEST_F(FirmwareLogs, BadLogsAreErrorsNamingTheFileAndLine) {
  EXPECT_THAT(ErrorOf([&] { ImportFirmwareLogs(dir()); }), HasSubstr("no firmware logs"));
  EXPECT_THAT(ErrorOf([&] { ImportFirmwareLogs((dir_ / "missing").string()); }),
              HasSubstr("not a directory"));
  WriteLogs("0001", {{1.0, 3.0, "SYS_SAFE", 0, 0, 0}});
  EXPECT_THAT(ErrorOf([&] { ImportFirmwareLogs(dir()); }), HasSubstr("no driven stretch"));
  {
    std::ofstream act(dir_ / "actuation_0001.csv");
    act << kActuationHeader
        << "1.000000,0.0,0.0,SYS_SAFE,0\n1.010000,zero,0.0,SYS_SAFE,0\n1.020000,0.0,0.0,SYS_SAFE,"
           "0\n";
  }
  EXPECT_THAT(
      ErrorOf([&] { ImportFirmwareLogs(dir()); }),
      HasSubstr("actuation_0001.csv:3: column 'pwm_left_us': 'zero' is not a finite number"));
  {
    std::ofstream act(dir_ / "actuation_0001.csv");
    act << kActuationHeader << "1.000000,0.0,0.0,SYS_SAFE\n1.010000,0.0,0.0,SYS_SAFE,0\n";
  }
  EXPECT_THAT(ErrorOf([&] { ImportFirmwareLogs(dir()); }),
              HasSubstr("actuation_0001.csv:2: 4 fields where the header has 5"));
  {
    std::ofstream act(dir_ / "actuation_0001.csv");
    act << "time_s,left,right\n";
  }
  EXPECT_THAT(ErrorOf([&] { ImportFirmwareLogs(dir()); }),
              HasSubstr("actuation_0001.csv:1: not a firmware actuation log: the header must be "
                        "'time_s,pwm_left_us,pwm_right_us,state,armed'"));
  FirmwareLogImportOptions o;
  o.sample_time_s = 0.0;
  EXPECT_THAT(ErrorOf([&] { ImportFirmwareLogs(dir(), o); }),
              HasSubstr("sample time 0 s must be > 0"));
}

}  // namespace
}  // namespace ugv
