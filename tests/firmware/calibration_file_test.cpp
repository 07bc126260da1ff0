// The calibration file's format (calibration_file.h): what is written is read
// back, and each malformed file is refused with the field that is wrong.

#include "ugv/firmware/calibration_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace ugv::firmware {
namespace {

MagFitResult AFit() {
  MagFitResult fit;
  fit.ok = true;
  fit.calibration.hard_iron_ut = {11.25, -7.5};
  fit.calibration.soft_iron_correction << 0.9117801, -0.0701370, -0.0701370, 1.1021525;
  fit.calibration.field_ut = 22.955;
  fit.rms_residual_ut = 0.31;
  fit.coverage_rad = 6.2;
  fit.samples = 352;
  return fit;
}

std::string Refusal(const std::string& text) {
  std::string why;
  EXPECT_FALSE(CalibrationFromJson(text, &why)) << text;
  return why;
}

TEST(CalibrationFile, WhatIsWrittenIsReadBackExactly) {
  const MagFitResult fit = AFit();
  const std::string text = CalibrationToJson(fit);
  std::string why;
  const auto c = CalibrationFromJson(text, &why);
  ASSERT_TRUE(c) << why;
  EXPECT_EQ(c->hard_iron_ut, fit.calibration.hard_iron_ut);
  EXPECT_EQ(c->soft_iron_correction, fit.calibration.soft_iron_correction);
  EXPECT_EQ(c->field_ut, fit.calibration.field_ut);
  // The fit's quality is there for the reader of the file.
  EXPECT_NE(text.find("\"samples\": 352"), std::string::npos) << text;
  EXPECT_NE(text.find("\"rms_residual_ut\": 0.31"), std::string::npos) << text;
  EXPECT_EQ(text.back(), '\n');
}

TEST(CalibrationFile, TheQualityFieldsAreOptional) {
  std::string why;
  const auto c = CalibrationFromJson(
      R"({"hard_iron_ut":[1,2],"soft_iron_correction":[1,0,0,1],"field_ut":20})", &why);
  ASSERT_TRUE(c) << why;
  EXPECT_EQ(c->hard_iron_ut, Eigen::Vector2d(1, 2));
  EXPECT_EQ(c->field_ut, 20.0);
}

TEST(CalibrationFile, MalformedFilesAreRefusedNamingTheField) {
  EXPECT_EQ(Refusal("not json"), "mag_calibration.json: not a JSON object");
  EXPECT_EQ(Refusal("[1, 2]"), "mag_calibration.json: not a JSON object");
  EXPECT_EQ(Refusal(R"({"hard_iron_ut":[1]})"),
            "mag_calibration.json: field 'hard_iron_ut' must be 2 finite numbers");
  EXPECT_EQ(Refusal(R"({"hard_iron_ut":[1,"x"]})"),
            "mag_calibration.json: field 'hard_iron_ut' must be 2 finite numbers");
  EXPECT_EQ(Refusal(R"({"hard_iron_ut":[1,2],"soft_iron_correction":[1,0,0]})"),
            "mag_calibration.json: field 'soft_iron_correction' must be 4 finite numbers");
  EXPECT_EQ(Refusal(R"({"hard_iron_ut":[1,2],"soft_iron_correction":[1,0,0,1]})"),
            "mag_calibration.json: field 'field_ut' missing");
  EXPECT_EQ(Refusal(R"({"hard_iron_ut":[1,2],"soft_iron_correction":[1,0,0,1],"field_ut":"20"})"),
            "mag_calibration.json: field 'field_ut' missing");
}

TEST(CalibrationFile, ASingularCorrectionIsRefused) {
  EXPECT_EQ(Refusal(R"({"hard_iron_ut":[1,2],"soft_iron_correction":[1,2,2,4],"field_ut":20})"),
            "mag_calibration.json: field 'soft_iron_correction' is singular");
}

TEST(CalibrationFile, NoReasonIsNeeded) { EXPECT_FALSE(CalibrationFromJson("{}", nullptr)); }

}  // namespace
}  // namespace ugv::firmware
