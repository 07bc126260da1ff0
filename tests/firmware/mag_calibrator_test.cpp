// The magnetometer calibrator (mag_calibrator.h): loading the stored calibration,
// a calibration run from the first sample to the fit in use, and its failures.

#include "ugv/firmware/mag_calibrator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <string>

#include "ugv/core/angles.h"
#include "ugv/firmware/calibration_file.h"
#include "ugv/firmware/ram_storage.h"

namespace ugv::firmware {
namespace {

constexpr std::int64_t kPeriodUs = 10'000;

// A field with hard iron (11, -7) µT and a symmetric soft iron, at body heading psi.
SensorData Sample(double psi, double yaw_rate_rad_s, bool mag_ok = true) {
  const Eigen::Matrix2d soft{{1.1, 0.07}, {0.07, 0.9}};
  const Eigen::Vector2d m =
      soft * (20.0 * Eigen::Vector2d(std::cos(psi), -std::sin(psi))) + Eigen::Vector2d(11, -7);
  SensorData s;
  s.mag.field_ut[0] = m.x();
  s.mag.field_ut[1] = m.y();
  s.mag_ok = mag_ok;
  s.imu.gyro_rad_s[2] = yaw_rate_rad_s;
  return s;
}

// Turns at 2 rad/s from now_us until the collection ends; returns the periods taken.
int Turn(MagCalibrator& cal, std::int64_t& now_us, bool mag_ok = true) {
  double psi = 0.0;
  int periods = 0;
  while (cal.collecting() && periods < 100'000) {
    now_us += kPeriodUs;
    psi += 2.0 * 0.01;
    cal.Collect(Sample(psi, 2.0, mag_ok), kPeriodUs, now_us);
    ++periods;
  }
  return periods;
}

/// A storage whose writes fail (a full or write-protected card).
class ReadOnlyStorage final : public Storage {
 public:
  bool Mount(std::string*) override { return true; }
  std::vector<FileInfo> List() override { return {}; }
  bool ReadFile(std::string_view, std::string*, std::string*) override { return false; }
  bool WriteFileAtomic(std::string_view, std::string_view) override { return false; }
  bool Remove(std::string_view) override { return false; }
  int CreateNew(std::string_view) override { return -1; }
  bool Append(int, std::span<const char>) override { return false; }
  void Close(int) override {}
};

TEST(MagCalibrator, LoadsTheStoredCalibration) {
  RamStorage storage;
  storage.WriteFileAtomic(
      kCalibrationFile,
      R"({"hard_iron_ut":[11,-7],"soft_iron_correction":[1,0,0,1],"field_ut":20})");
  MagCalibrator cal(7.0, 40.0);
  EXPECT_TRUE(cal.Load(storage));
  EXPECT_TRUE(cal.calibrated());
  EXPECT_EQ(cal.message(), "loaded mag_calibration.json");
  SensorData s = Sample(0.0, 0.0);
  s.mag.field_ut[0] = 31;  // (20, 0) after the hard iron: north ahead
  s.mag.field_ut[1] = -7;
  cal.Correct(s);
  EXPECT_TRUE(s.mag_calibrated);
  EXPECT_EQ(s.mag_cal_x_ut, 20.0);
  EXPECT_EQ(s.mag_cal_y_ut, 0.0);
  EXPECT_EQ(s.mag_heading_rad, 0.0);
}

TEST(MagCalibrator, AMissingOrMalformedFileLeavesItUncalibratedAndSaysWhy) {
  RamStorage storage;
  MagCalibrator cal(7.0, 40.0);
  EXPECT_FALSE(cal.Load(storage));
  EXPECT_FALSE(cal.calibrated());
  EXPECT_EQ(cal.message(), "no calibration stored: run `calibration`");
  storage.WriteFileAtomic(kCalibrationFile, R"({"hard_iron_ut":[1]})");
  EXPECT_FALSE(cal.Load(storage));
  EXPECT_EQ(cal.message(), "mag_calibration.json: field 'hard_iron_ut' must be 2 finite numbers");
}

TEST(MagCalibrator, UncalibratedTheSampleHasNoHeading) {
  MagCalibrator cal(7.0, 40.0);
  cal.SetUncalibrated("no storage");
  EXPECT_EQ(cal.message(), "no storage");
  SensorData s = Sample(0.3, 0.0);
  s.mag_cal_x_ut = 5;
  cal.Correct(s);
  EXPECT_FALSE(s.mag_calibrated);
  EXPECT_EQ(s.mag_cal_x_ut, 0.0);
  EXPECT_TRUE(std::isnan(s.mag_heading_rad));
}

TEST(MagCalibrator, ARunCollectsUntilTheTurnIsCompleteThenTheFitIsStoredAndUsed) {
  RamStorage storage;
  MagCalibrator cal(7.0, 40.0);
  cal.SetUncalibrated("none yet");
  std::int64_t now = 5'000'000;
  cal.Collect(Sample(0, 2.0), kPeriodUs, now);  // no run: nothing happens
  EXPECT_FALSE(cal.fit_due());
  cal.Begin(now);
  EXPECT_TRUE(cal.collecting());
  EXPECT_EQ(cal.message(), "calibration running: rotating in place");
  EXPECT_NEAR(Turn(cal, now), 350, 1);  // 7 rad at 2 rad/s, 10 ms periods (rounding of the sum)
  EXPECT_TRUE(cal.fit_due());
  EXPECT_FALSE(cal.calibrated()) << "used only once fitted";

  const CalibrationOutcome r = cal.Finish(&storage);
  EXPECT_TRUE(r.ok) << r.message.view();
  EXPECT_TRUE(r.message.view().starts_with("calibration done: hard iron (11.00, -7.00) uT"))
      << r.message.view();
  EXPECT_EQ(cal.message(), r.message.view());
  EXPECT_FALSE(cal.fit_due());
  EXPECT_FALSE(cal.collecting());
  EXPECT_TRUE(cal.calibrated());
  std::string text, why;
  ASSERT_TRUE(storage.ReadFile(kCalibrationFile, &text, nullptr));
  EXPECT_TRUE(CalibrationFromJson(text, &why)) << why;
  // The calibrated heading is the body heading (a symmetric soft iron is recovered exactly).
  for (double psi : {-2.5, -0.4, 0.0, 1.0, 3.0}) {
    SensorData s = Sample(psi, 0.0);
    cal.Correct(s);
    EXPECT_NEAR(WrapAngle(s.mag_heading_rad - psi), 0.0, 1e-6) << psi;
  }
}

TEST(MagCalibrator, WithoutAStorageTheFitIsKeptInMemory) {
  MagCalibrator cal(7.0, 40.0);
  std::int64_t now = 0;
  cal.Begin(now);
  Turn(cal, now);
  const CalibrationOutcome r = cal.Finish(nullptr);
  EXPECT_TRUE(r.ok);
  EXPECT_TRUE(r.message.view().ends_with(" (kept in memory: no storage)")) << r.message.view();
  EXPECT_TRUE(cal.calibrated());
}

TEST(MagCalibrator, AStorageThatRefusesTheFileFailsTheRun) {
  ReadOnlyStorage storage;
  MagCalibrator cal(7.0, 40.0);
  std::int64_t now = 0;
  cal.Begin(now);
  Turn(cal, now);
  const CalibrationOutcome r = cal.Finish(&storage);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.message.view(), "calibration failed: cannot write mag_calibration.json");
  EXPECT_FALSE(cal.calibrated());
}

TEST(MagCalibrator, NoTurnTimesOut) {
  MagCalibrator cal(7.0, 3.0);
  std::int64_t now = 1'000'000;
  cal.Begin(now);
  int periods = 0;
  while (cal.collecting()) {
    now += kPeriodUs;
    cal.Collect(Sample(0.0, 0.1), kPeriodUs, now);
    ++periods;
  }
  EXPECT_EQ(periods, 301);  // more than 3 s after the start
  const CalibrationOutcome r = cal.Finish(nullptr);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.message.view(), "calibration failed: timed out after 3 s, turned 17 deg");
  EXPECT_EQ(cal.message(), r.message.view());
}

TEST(MagCalibrator, AMagnetometerOfflineThroughTheTurnGivesNoFit) {
  MagCalibrator cal(7.0, 40.0);
  std::int64_t now = 0;
  cal.Begin(now);
  Turn(cal, now, /*mag_ok=*/false);
  const CalibrationOutcome r = cal.Finish(nullptr);
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(r.message.view().starts_with("calibration failed: ")) << r.message.view();
  EXPECT_FALSE(cal.calibrated());
}

TEST(MagCalibrator, ACancelledRunCollectsNoMore) {
  MagCalibrator cal(7.0, 40.0);
  cal.Begin(0);
  cal.Collect(Sample(0, 2.0), kPeriodUs, kPeriodUs);
  cal.Cancel();
  EXPECT_FALSE(cal.collecting());
  cal.Collect(Sample(0, 1000.0), kPeriodUs, 2 * kPeriodUs);
  EXPECT_FALSE(cal.fit_due());
}

TEST(MagCalibrator, AFullSampleBufferEndsTheCollection) {
  MagCalibrator cal(1e9, 1e9);  // neither the turn nor the time ends it
  cal.Begin(0);
  std::int64_t now = 0;
  std::size_t periods = 0;
  double psi = 0.0;
  while (cal.collecting()) {
    now += kPeriodUs;
    psi += 0.01;
    cal.Collect(Sample(psi, 1.0), kPeriodUs, now);
    ++periods;
  }
  EXPECT_EQ(periods, kMaxCalSamples);
  EXPECT_TRUE(cal.fit_due());
}

}  // namespace
}  // namespace ugv::firmware
