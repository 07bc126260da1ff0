// Datasets from ROS 1 bags (rosbag/bag_import.h): bags written with ROS's own bag
// library (bag_writer.cpp) holding the thesis topics — PWM_cmd commands at 10 Hz,
// wheel speeds at 50 Hz, the firmware's state and armed flag — imported and checked
// number by number; the errors a user meets; `ugv import rosbag` end to end.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "../cli/cli_util.h"
#include "bag_writer.h"
#include "ugv/core/error.h"
#include "ugv/mavlink/system_mode.h"
#include "ugv/rosbag/bag_import.h"
#include "ugv/sysid/data/manifest.h"

namespace ugv {
namespace {

namespace fs = std::filesystem;
using test::BagSpec;
using test::kBagStart_s;
using ::testing::HasSubstr;

constexpr std::uint32_t Mode(mavlink::SystemMode m) { return mavlink::ToCustomMode(m); }

// Wheel speeds ramp (left 10 (t - t0), right -5 (t - t0)) so an interval's mean is checkable.
double Left(double t) { return 10.0 * (t - kBagStart_s); }
double Right(double t) { return -5.0 * (t - kBagStart_s); }

// Wheel speeds at 50 Hz over [kBagStart_s, to_s].
void AddWheels(BagSpec& spec, double to_s) {
  for (int j = 0; kBagStart_s + 0.02 * j <= to_s + 1e-9; ++j) {
    const double t = kBagStart_s + 0.02 * j;
    spec.wheels.push_back({t, Left(t), Right(t)});
  }
}

// Commands at 10 Hz on [from_s, to_s), at the 0.05 s phase.
void AddCommands(BagSpec& spec, double from_s, double to_s, double left_us, double right_us) {
  for (int k = 0; from_s + 0.05 + 0.1 * k < to_s; ++k)
    spec.commands.push_back({from_s + 0.05 + 0.1 * k, left_us, right_us});
}

class RosbagImport : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ("ugv_rosbag_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  std::string Bag(const BagSpec& spec, const std::string& name = "drive.bag") {
    const std::string path = (dir_ / name).string();
    test::WriteBag(path, spec);
    return path;
  }
  // A drive as the project's MAVLink bridge records it: safe, armed in auto for 10 s
  // (two PWM levels), manual for 5 s, then disarmed with the commands still coming.
  static BagSpec FirmwareDrive() {
    BagSpec s;
    const double t0 = kBagStart_s;
    s.states = {{t0, Mode(mavlink::SystemMode::kSafe), false},
                {t0 + 1.0, Mode(mavlink::SystemMode::kRunAuto), true},
                {t0 + 11.0, Mode(mavlink::SystemMode::kRunManual), true},
                {t0 + 16.0, Mode(mavlink::SystemMode::kSafe), false}};
    AddCommands(s, t0, t0 + 1.0, 0.0, 0.0);
    AddCommands(s, t0 + 1.0, t0 + 6.0, 5000.0, 5000.0);
    AddCommands(s, t0 + 6.0, t0 + 11.0, 8000.0, -8000.0);
    AddCommands(s, t0 + 11.0, t0 + 16.0, -3000.0, 3000.0);
    AddCommands(s, t0 + 16.0, t0 + 18.0, 0.0, 0.0);
    AddWheels(s, t0 + 18.0);
    return s;
  }
  fs::path dir_;
};

TEST_F(RosbagImport, FirmwareStateSplitsAtTheModeChangeAndTheDisarm) {
  RosbagImportOptions o;
  o.import.validation_every = 2;
  const FirmwareLogImport r = ImportRosbag(Bag(FirmwareDrive()), o);
  ASSERT_EQ(r.experiments.size(), 2u);
  const FirmwareExperiment& a = r.experiments[0];
  const FirmwareExperiment& m = r.experiments[1];
  EXPECT_EQ(a.name, "auto_01");
  EXPECT_EQ(a.kind, "rosbag-auto");
  EXPECT_EQ(a.role, ExperimentRole::kEstimation);
  EXPECT_EQ(m.name, "manual_02");
  EXPECT_EQ(m.kind, "rosbag-manual");
  EXPECT_EQ(m.role, ExperimentRole::kValidation);
  // From the first auto command (t0 + 1.05) to the last (t0 + 10.95): 100 rows; manual 50.
  ASSERT_EQ(a.time_s.size(), 100u);
  ASSERT_EQ(m.time_s.size(), 50u);
  EXPECT_NEAR(a.firmware_time_s.front(), kBagStart_s + 1.05, 1e-9);
  EXPECT_NEAR(m.firmware_time_s.front(), kBagStart_s + 11.05, 1e-9);
  EXPECT_DOUBLE_EQ(a.pwm_left_us[0], 5000.0);
  EXPECT_DOUBLE_EQ(a.pwm_left_us[49], 5000.0);
  EXPECT_DOUBLE_EQ(a.pwm_left_us[50], 8000.0);
  EXPECT_DOUBLE_EQ(a.pwm_right_us[50], -8000.0);
  EXPECT_DOUBLE_EQ(m.pwm_left_us[0], -3000.0);
  EXPECT_DOUBLE_EQ(m.pwm_right_us[49], 3000.0);
  // Row k: the mean over (t_k - Ts, t_k] of the 50 Hz speeds, each standing for its own
  // 0.02 s period: of a ramp, the ramp at t_k - 0.04 s.
  for (const FirmwareExperiment* e : {&a, &m})
    for (std::size_t k = 0; k < e->time_s.size(); ++k) {
      const double t = e->firmware_time_s[k];
      ASSERT_NEAR(e->omega_left_rad_s[k], Left(t - 0.04), 1e-6) << e->name << " row " << k;
      ASSERT_NEAR(e->omega_right_rad_s[k], Right(t - 0.04), 1e-6) << e->name << " row " << k;
    }
}

TEST_F(RosbagImport, WithoutTheFirmwareStateEveryStretchOfCommandsIsAnExperiment) {
  BagSpec s;
  AddCommands(s, kBagStart_s, kBagStart_s + 5.0, 4000.0, 4000.0);
  AddCommands(s, kBagStart_s + 7.0, kBagStart_s + 12.0, -4000.0, 6000.0);  // after a 2 s gap
  AddWheels(s, kBagStart_s + 12.0);
  const RosbagImportOptions defaults;
  const FirmwareLogImport r = ImportRosbag(Bag(s), defaults);
  ASSERT_EQ(r.experiments.size(), 2u);
  EXPECT_EQ(r.experiments[0].name, "bag_01");
  EXPECT_EQ(r.experiments[1].name, "bag_02");
  EXPECT_EQ(r.experiments[0].kind, "rosbag-bag");
  EXPECT_EQ(r.experiments[0].time_s.size(), 50u);
  EXPECT_EQ(r.experiments[1].time_s.size(), 50u);
  EXPECT_DOUBLE_EQ(r.experiments[1].pwm_right_us[0], 6000.0);
  EXPECT_THAT(r.notes, ::testing::Contains(HasSubstr("gap of 2.100 s in the actuation log")));
  EXPECT_THAT(r.files, ::testing::ElementsAre("/SMC_cmd", "/wheel_speeds"));
}

TEST_F(RosbagImport, OdometryOfTheTracksGivesTheSameWheelSpeedsAsTheJointStates) {
  BagSpec joints;
  AddCommands(joints, kBagStart_s, kBagStart_s + 5.0, 4000.0, -2000.0);
  AddWheels(joints, kBagStart_s + 5.0);
  BagSpec odometry = joints;
  odometry.odometry = true;
  odometry.wheel_topic = "/wheel_odom";
  odometry.wheel_radius_m = 0.0215;
  odometry.track_width_m = 0.2;
  RosbagImportOptions o;
  o.geometry = {0.0215, 0.2};
  const FirmwareLogImport a = ImportRosbag(Bag(joints, "joints.bag"), o);
  o.wheel_topic = "wheel_odom";  // a relative name is the same topic
  const FirmwareLogImport b = ImportRosbag(Bag(odometry, "odometry.bag"), o);
  ASSERT_EQ(a.experiments.size(), 1u);
  ASSERT_EQ(b.experiments.size(), 1u);
  ASSERT_EQ(a.experiments[0].time_s.size(), b.experiments[0].time_s.size());
  for (std::size_t k = 0; k < a.experiments[0].time_s.size(); ++k) {
    EXPECT_NEAR(a.experiments[0].omega_left_rad_s[k], b.experiments[0].omega_left_rad_s[k], 1e-9);
    EXPECT_NEAR(a.experiments[0].omega_right_rad_s[k], b.experiments[0].omega_right_rad_s[k], 1e-9);
  }
}

TEST_F(RosbagImport, HeaderStampsReplaceTheBagTimesWhenAsked) {
  BagSpec s;
  AddCommands(s, kBagStart_s, kBagStart_s + 5.0, 4000.0, 4000.0);
  AddWheels(s, kBagStart_s + 5.0);
  s.header_offset_s = 500.0;
  const std::string bag = Bag(s);
  RosbagImportOptions o;
  EXPECT_NEAR(ImportRosbag(bag, o).experiments.at(0).firmware_time_s.front(), kBagStart_s + 0.05,
              1e-9);
  o.header_stamps = true;
  EXPECT_NEAR(ImportRosbag(bag, o).experiments.at(0).firmware_time_s.front(), kBagStart_s + 500.05,
              1e-9);
}

TEST_F(RosbagImport, ErrorsNameTheBagTheTopicAndWhatTheBagHas) {
  const RosbagImportOptions defaults;
  auto message = [&](const std::string& bag, const RosbagImportOptions& o) {
    try {
      ImportRosbag(bag, o);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  BagSpec renamed;
  AddCommands(renamed, kBagStart_s, kBagStart_s + 5.0, 1.0, 1.0);
  AddWheels(renamed, kBagStart_s + 5.0);
  renamed.pwm_topic = "/PWM_cmd";
  const std::string bag = Bag(renamed);
  EXPECT_THAT(message(bag, defaults),
              HasSubstr(bag + ": no topic /SMC_cmd (motor commands); the bag has /PWM_cmd "
                              "(ugv_ros/PWM_cmd), /wheel_speeds (sensor_msgs/JointState)"));
  RosbagImportOptions wheels_wrong;
  wheels_wrong.pwm_topic = "/PWM_cmd";
  wheels_wrong.wheel_topic = "/PWM_cmd";
  EXPECT_THAT(
      message(bag, wheels_wrong),
      HasSubstr("topic /PWM_cmd is ugv_ros/PWM_cmd: wheel speeds must be sensor_msgs/JointState"));

  const std::string wrong = (dir_ / "wrong.bag").string();
  test::WriteBagWithWrongCommandType(wrong);
  EXPECT_THAT(message(wrong, defaults), HasSubstr("topic /SMC_cmd is std_msgs/Float64 (MD5 "));
  EXPECT_THAT(message(wrong, defaults),
              HasSubstr("not a PWM_cmd (Header header, float64 PWM_left, float64 PWM_right)"));

  BagSpec half = FirmwareDrive();
  half.state_without_armed = true;
  EXPECT_THAT(message(Bag(half, "half.bag"), defaults),
              HasSubstr("has /firmware/state but not /firmware/armed"));

  const std::string text = (dir_ / "notes.bag").string();
  std::ofstream(text) << "not a bag\n";
  EXPECT_THAT(message(text, defaults), HasSubstr(text + ": not a readable ROS 1 bag"));
  EXPECT_THAT(message((dir_ / "missing.bag").string(), defaults),
              HasSubstr("missing.bag: no such bag file"));
}

TEST(RosbagPwmCmd, DeclaredMd5IsTheOneRosComputesFromTheDefinition) {
  EXPECT_EQ(test::PwmCmdMd5Declared(), test::PwmCmdMd5FromDefinition());
}

TEST_F(RosbagImport, CommandLineWritesADatasetTheIdentificationReads) {
  const std::string bag = Bag(FirmwareDrive());
  const std::string out = (dir_ / "dataset").string();
  const auto r =
      testing_cli::RunUgv("import rosbag " + bag + " --out " + out + " --validation-every 2");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(
      r.out, HasSubstr("imported 2 experiments (1 estimation, 1 validation, 15.0 s) from the bag"));
  const RoleSplit data = LoadManifestData(out + "/dataset.yaml");
  EXPECT_EQ(data.estimation.experiments().size(), 1u);
  EXPECT_EQ(data.validation.experiments().size(), 1u);
  EXPECT_THAT(testing_cli::Slurp(out + "/dataset.yaml"), HasSubstr("generator: ugv import rosbag"));
  // The dataset is not replaced without --force.
  const auto again = testing_cli::RunUgv("import rosbag " + bag + " --out " + out);
  EXPECT_EQ(again.status, 1);
  EXPECT_THAT(again.err, HasSubstr("a dataset already exists there (pass --force to overwrite)"));
}

}  // namespace
}  // namespace ugv
