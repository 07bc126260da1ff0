// The `preprocessing:` block of dataset.yaml and its command-line overrides:
// applied to estimation and validation data, strictly validated with the file
// and line in every message.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "ugv/core/error.h"
#include "ugv/sysid/data/data_source.h"
#include "ugv/sysid/data/manifest.h"

namespace ugv {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

class PreprocessManifest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        std::filesystem::path(::testing::TempDir()) /
        ("ugv_pre_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    // u = 10 + t, y = 5 at every sample, with a ramp in u: easy to check.
    std::string csv = "time_s,u,y\n";
    for (int t = 0; t < 40; ++t)
      csv += std::to_string(0.1 * t) + "," + std::to_string(10 + t) + ",5\n";
    Write("e1.csv", csv);
    Write("v1.csv", csv);
  }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p) << text;
    return p;
  }
  // A manifest (Ts = 0.1 s, Nyquist 5 Hz) ending with `tail`, whose first line is line 9.
  std::string Yaml(const std::string& name, const std::string& tail) {
    return Write(name,
                 "format: ugv-dataset\n"                                      // 1
                 "version: 1\n"                                               // 2
                 "sample_time_s: 0.1\n"                                       // 3
                 "inputs: [{name: u}]\n"                                      // 4
                 "outputs: [{name: y}]\n"                                     // 5
                 "experiments:\n"                                             // 6
                 "  - {name: e1, file: e1.csv, role: estimation, kind: a}\n"  // 7
                 "  - {name: v1, file: v1.csv, role: validation, kind: b}\n"  // 8
                     + tail);
  }
  template <typename F>
  std::string ErrorOf(F f) {
    try {
      f();
    } catch (const InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << "expected an InputError";
    return "";
  }
  std::filesystem::path dir_;
};

TEST_F(PreprocessManifest, BlockIsReadAndAppliedToBothRoles) {
  const std::string m = Yaml("m.yaml",
                             "preprocessing:\n  detrend: constant\n  lowpass_hz: 1.5\n"
                             "  clip_outliers: 4\n");
  const Manifest man = LoadManifest(m);
  EXPECT_EQ(man.preprocessing.detrend, Preprocessing::Detrend::kConstant);
  EXPECT_EQ(man.preprocessing.lowpass_hz, 1.5);
  EXPECT_EQ(man.preprocessing.clip_outliers, 4.0);
  const RoleSplit s = LoadManifestData(m);
  EXPECT_EQ(s.preprocessing, man.preprocessing);
  for (const Dataset* d : {&s.estimation, &s.validation}) {
    const Experiment& e = d->experiments()[0];
    EXPECT_LT(std::abs(e.u.mean()), 1e-12) << e.name;
    EXPECT_LT(e.y.cwiseAbs().maxCoeff(), 1e-12)
        << e.name;  // y = 5: kept by the filter, then detrended
  }
}

TEST_F(PreprocessManifest, LinearDetrendOfTheManifestRemovesTheRamp) {
  const RoleSplit s = LoadManifestData(Yaml("m.yaml", "preprocessing: {detrend: linear}\n"));
  EXPECT_LT(s.validation.experiments()[0].u.cwiseAbs().maxCoeff(), 1e-12);
}

TEST_F(PreprocessManifest, WithoutABlockNothingIsApplied) {
  const RoleSplit s = LoadManifestData(Yaml("m.yaml", ""));
  EXPECT_FALSE(s.preprocessing.active());
  EXPECT_EQ(s.estimation.experiments()[0].u(3, 0), 13.0);
}

TEST_F(PreprocessManifest, WrittenManifestKeepsTheBlock) {
  Manifest man = LoadManifest(Yaml("m.yaml", "preprocessing: {lowpass_hz: 2, detrend: linear}\n"));
  const std::string out = (dir_ / "w.yaml").string();
  WriteManifest(out, man);
  EXPECT_EQ(LoadManifest(out).preprocessing, man.preprocessing);
  man.preprocessing = {};
  WriteManifest(out, man);
  std::stringstream text;
  text << std::ifstream(out).rdbuf();
  EXPECT_EQ(text.str().find("preprocessing"),
            std::string::npos);  // files without it stay as before
}

TEST_F(PreprocessManifest, ErrorsNameFileLineAndKey) {
  const std::string p1 = Yaml("m1.yaml", "preprocessing:\n  detrend: constant\n  lowpas_hz: 1\n");
  EXPECT_THAT(
      ErrorOf([&] { LoadManifest(p1); }),
      AllOf(HasSubstr(p1 + ":11"), HasSubstr("unknown key 'lowpas_hz'"), HasSubstr("lowpass_hz")));
  const std::string p2 = Yaml("m2.yaml", "preprocessing:\n  detrend: quadratic\n");
  EXPECT_THAT(
      ErrorOf([&] { LoadManifest(p2); }),
      AllOf(HasSubstr(p2 + ":10"), HasSubstr("preprocessing.detrend"), HasSubstr("'quadratic'")));
  const std::string p3 = Yaml("m3.yaml", "preprocessing:\n  lowpass_hz: -1\n");
  EXPECT_THAT(
      ErrorOf([&] { LoadManifest(p3); }),
      AllOf(HasSubstr(p3 + ":10"), HasSubstr("preprocessing.lowpass_hz"), HasSubstr(">= 0")));
  const std::string p4 = Yaml("m4.yaml", "preprocessing:\n  detrend: none\n  clip_outliers: -3\n");
  EXPECT_THAT(
      ErrorOf([&] { LoadManifest(p4); }),
      AllOf(HasSubstr(p4 + ":11"), HasSubstr("preprocessing.clip_outliers"), HasSubstr("-3")));
  const std::string p5 = Yaml("m5.yaml", "preprocessing:\n  lowpass_hz: 5\n");
  EXPECT_THAT(ErrorOf([&] { LoadManifest(p5); }),
              AllOf(HasSubstr(p5 + ":10"), HasSubstr("5 Hz"), HasSubstr("Nyquist frequency 5 Hz")));
  const std::string p6 = Yaml("m6.yaml", "preprocessing:\n  clip_outliers: lots\n");
  EXPECT_THAT(ErrorOf([&] { LoadManifest(p6); }),
              AllOf(HasSubstr(p6 + ":10"), HasSubstr("expected a number"), HasSubstr("'lots'")));
  const std::string p7 = Yaml("m7.yaml", "preprocessing: constant\n");
  EXPECT_THAT(ErrorOf([&] { LoadManifest(p7); }),
              AllOf(HasSubstr(p7 + ":9"), HasSubstr("mapping")));
}

TEST_F(PreprocessManifest, GivenFlagsOverrideTheManifestAndOthersDoNot) {
  DataSource src;
  src.path = Yaml("m.yaml", "preprocessing: {detrend: constant, clip_outliers: 3}\n");
  // Not given: the manifest's detrending holds even though preprocess says none.
  RoleSplit s = LoadDataSource(src);
  EXPECT_EQ(s.preprocessing.detrend, Preprocessing::Detrend::kConstant);
  EXPECT_LT(std::abs(s.estimation.experiments()[0].u.mean()), 1e-12);
  // Given: --detrend none wins; clip_outliers still comes from the manifest.
  src.preprocess.detrend = Preprocessing::Detrend::kNone;
  src.preprocess_given.detrend = true;
  s = LoadDataSource(src);
  EXPECT_EQ(s.preprocessing.detrend, Preprocessing::Detrend::kNone);
  EXPECT_EQ(s.preprocessing.clip_outliers, 3.0);
  EXPECT_EQ(s.validation.experiments()[0].u(3, 0), 13.0);
  // A given cutoff is checked against the manifest's sample time, named by
  // setting (the field's name unless the caller names it, as the CLI its flag).
  src.preprocess.lowpass_hz = 6.0;
  src.preprocess_given.lowpass_hz = true;
  EXPECT_THAT(
      ErrorOf([&] { LoadDataSource(src); }),
      AllOf(HasSubstr("lowpass_hz"), HasSubstr("6 Hz"), HasSubstr("Nyquist frequency 5 Hz")));
  src.names.lowpass_hz = "--lowpass";
  src.preprocess.lowpass_hz = -1.0;
  EXPECT_THAT(ErrorOf([&] { LoadDataSource(src); }),
              AllOf(HasSubstr("--lowpass"), HasSubstr(">= 0")));
}

TEST_F(PreprocessManifest, CsvSourceAppliesItsPreprocessingToBothParts) {
  DataSource src;
  src.path = (dir_ / "e1.csv").string();
  src.inputs = {"u"};
  src.outputs = {"y"};
  src.sample_time_s = 0.1;
  src.val_path = (dir_ / "v1.csv").string();
  src.preprocess.detrend = Preprocessing::Detrend::kLinear;
  const RoleSplit s = LoadDataSource(src);
  EXPECT_LT(s.estimation.experiments()[0].u.cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(s.validation.experiments()[0].u.cwiseAbs().maxCoeff(), 1e-12);
  src.preprocess.clip_outliers = -0.5;
  EXPECT_THAT(ErrorOf([&] { LoadDataSource(src); }), HasSubstr("clip_outliers"));
}

// In-memory data (arrays from another program) get what a CSV source gets.
TEST_F(PreprocessManifest, InMemoryDataArePreprocessedAndCheckedAsACsvSource) {
  DataSource src;
  src.path = (dir_ / "e1.csv").string();
  src.inputs = {"u"};
  src.outputs = {"y"};
  src.sample_time_s = 0.1;
  src.val_path = (dir_ / "v1.csv").string();
  src.preprocess.detrend = Preprocessing::Detrend::kLinear;
  const RoleSplit from_files = LoadDataSource(src);
  src.preprocess = {};
  const RoleSplit raw = LoadDataSource(src);
  Preprocessing linear;
  linear.detrend = Preprocessing::Detrend::kLinear;
  const RoleSplit in_memory = PrepareDataSource(raw.estimation, raw.validation, linear);
  EXPECT_EQ(in_memory.preprocessing, linear);
  // Bit for bit: the same steps in the same order (tolerance 0).
  EXPECT_EQ(in_memory.estimation.experiments()[0].u, from_files.estimation.experiments()[0].u);
  EXPECT_EQ(in_memory.validation.experiments()[0].y, from_files.validation.experiments()[0].y);
  // A cutoff at the Nyquist frequency, named as the caller names it.
  DataSource::Names names;
  names.lowpass_hz = "lowpass";
  Preprocessing fast;
  fast.lowpass_hz = 5.0;
  EXPECT_THAT(ErrorOf([&] { PrepareDataSource(raw.estimation, raw.validation, fast, names); }),
              AllOf(HasSubstr("lowpass"), HasSubstr("Nyquist frequency 5 Hz")));
  // Validation data must have the estimation data's channels and sample time.
  Dataset other(0.2, raw.estimation.inputs(), raw.estimation.outputs());
  other.Add(raw.validation.experiments()[0]);
  EXPECT_THAT(ErrorOf([&] { PrepareDataSource(raw.estimation, other, {}); }),
              HasSubstr("val_path: sample time 0.2 s differs from 0.1 s of path"));
  EXPECT_THAT(ErrorOf([&] { PrepareDataSource(Dataset(), Dataset(), {}); }),
              HasSubstr("path: no estimation experiment"));
}

}  // namespace
}  // namespace ugv
