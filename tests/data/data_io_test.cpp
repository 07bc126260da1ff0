// Data I/O (issue: foundation): CSV and .mat import, the dataset type and
// every documented error path, each naming the file, the line and the column.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <matio.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "ugv/core/csv.h"
#include "ugv/core/error.h"
#include "ugv/sysid/data/dataset.h"
#include "ugv/sysid/data/manifest.h"

namespace ugv {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

class DataFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::path(::testing::TempDir()) /
           ("ugv_data_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p) << text;
    return p;
  }
  // Runs `f` and returns the InputError message (fails if none is thrown).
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

const char* kGood =
    "time_s,pwm_left_us,pwm_right_us,omega_left_rad_s,omega_right_rad_s\n"
    "0.0,1000,2000,0.5,0.25\n"
    "0.1,1100,2100,0.6,0.35\n"
    "0.2,1200,2200,0.7,0.45\n";

TEST_F(DataFiles, CsvColumnsAreSelectedByName) {
  const std::string p = Write("a.csv", kGood);
  const Experiment e =
      ExperimentFromCsv(p, {"pwm_right_us", "pwm_left_us"}, {"omega_left_rad_s"}, 0.1, "time_s");
  ASSERT_EQ(e.samples(), 3);
  EXPECT_EQ(e.u(2, 0), 2200);
  EXPECT_EQ(e.u(2, 1), 1200);
  EXPECT_EQ(e.y(1, 0), 0.6);
}

TEST_F(DataFiles, QuotedHeaderTrailingCommaAndShortColumnAreRead) {
  // The shape of the Cascaded Tanks benchmark file.
  const std::string p = Write("b.csv", "\"u\",\"y\",\"Ts\",\n1,2,4,\n3,4,,\n");
  const CsvTable t = CsvTable::Read(p);
  EXPECT_THAT(t.Numbers("y"), ::testing::ElementsAre(2.0, 4.0));
  EXPECT_THAT(t.NumbersUntilEmpty("Ts"), ::testing::ElementsAre(4.0));
}

TEST_F(DataFiles, MissingColumnIsNamedWithTheAvailableOnes) {
  const std::string p = Write("c.csv", kGood);
  EXPECT_THAT(ErrorOf([&] { ExperimentFromCsv(p, {"pwm_l"}, {"omega_left_rad_s"}, 0.1); }),
              AllOf(HasSubstr(p), HasSubstr("no column 'pwm_l'"), HasSubstr("pwm_left_us")));
}

TEST_F(DataFiles, NonNumericCellNamesLineAndColumn) {
  const std::string p = Write("d.csv", "t,u,y\n0,1,2\n0.1,x1,3\n");
  EXPECT_THAT(ErrorOf([&] { ExperimentFromCsv(p, {"u"}, {"y"}, 0.1); }),
              AllOf(HasSubstr(p + ":3"), HasSubstr("'u'"), HasSubstr("not a number")));
}

TEST_F(DataFiles, NanAndInfAreRejected) {
  const std::string p = Write("e.csv", "u,y\n1,nan\n");
  EXPECT_THAT(ErrorOf([&] { ExperimentFromCsv(p, {"u"}, {"y"}, 0.1); }),
              AllOf(HasSubstr(p + ":2"), HasSubstr("'y'"), HasSubstr("not finite")));
  const std::string q = Write("e2.csv", "u,y\n1,2\ninf,3\n");
  EXPECT_THAT(ErrorOf([&] { ExperimentFromCsv(q, {"u"}, {"y"}, 0.1); }),
              AllOf(HasSubstr(q + ":3"), HasSubstr("'u'"), HasSubstr("not finite")));
}

TEST_F(DataFiles, RaggedRowNamesTheLine) {
  const std::string p = Write("f.csv", "u,y\n1,2\n3\n");
  EXPECT_THAT(ErrorOf([&] { CsvTable::Read(p); }), AllOf(HasSubstr(p + ":3"), HasSubstr("ragged")));
}

TEST_F(DataFiles, EmptyCellInASelectedColumnIsAnError) {
  const std::string p = Write("g.csv", "u,y\n1,2\n,3\n");
  EXPECT_THAT(ErrorOf([&] { ExperimentFromCsv(p, {"u"}, {"y"}, 0.1); }),
              AllOf(HasSubstr(p + ":3"), HasSubstr("empty cell")));
}

TEST_F(DataFiles, NonMonotonicTimeNamesTheLine) {
  const std::string p = Write("h.csv", "t,u,y\n0,1,1\n0.1,1,1\n0.1,1,1\n");
  EXPECT_THAT(ErrorOf([&] { ExperimentFromCsv(p, {"u"}, {"y"}, 0.1, "t"); }),
              AllOf(HasSubstr(p + ":4"), HasSubstr("'t'"), HasSubstr("not increasing")));
}

TEST_F(DataFiles, IrregularTimeNamesTheLine) {
  const std::string p = Write("i.csv", "t,u,y\n0,1,1\n0.1,1,1\n0.25,1,1\n");
  EXPECT_THAT(ErrorOf([&] { ExperimentFromCsv(p, {"u"}, {"y"}, 0.1, "t"); }),
              AllOf(HasSubstr(p + ":4"), HasSubstr("irregular")));
}

TEST_F(DataFiles, EmptyFileAndHeaderOnlyFileAreErrors) {
  const std::string p = Write("j.csv", "");
  EXPECT_THAT(ErrorOf([&] { CsvTable::Read(p); }), AllOf(HasSubstr(p), HasSubstr("empty file")));
  const std::string q = Write("k.csv", "u,y\n");
  EXPECT_THAT(ErrorOf([&] { CsvTable::Read(q); }), HasSubstr("no data rows"));
  EXPECT_THAT(ErrorOf([&] { CsvTable::Read((dir_ / "missing.csv").string()); }),
              HasSubstr("cannot open"));
}

TEST_F(DataFiles, WrittenCsvReadsBackExactly) {
  const std::string p = (dir_ / "w.csv").string();
  const std::vector<double> a = {0.1, 1.0 / 3.0, -2.5e-7}, b = {1, 2, 3};
  WriteCsv(p, {"a", "b"}, {a, b});
  const CsvTable t = CsvTable::Read(p);
  EXPECT_EQ(t.Numbers("a"), a);  // shortest round-trip formatting: exact
  EXPECT_EQ(t.Numbers("b"), b);
}

// Writes x (column vector of n) and m (n x 2) in the given .mat version.
void WriteMat(const std::string& path, mat_ft version) {
  mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, version);
  ASSERT_NE(mat, nullptr);
  double x[4] = {1, 2, 3, 4};
  double m[8] = {10, 20, 30, 40, 0.5, 0.6, 0.7, 0.8};  // column-major 4x2
  size_t dx[2] = {4, 1}, dm[2] = {4, 2};
  matvar_t* vx = Mat_VarCreate("x", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dx, x, 0);
  matvar_t* vm = Mat_VarCreate("m", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dm, m, 0);
  Mat_VarWrite(mat, vx, MAT_COMPRESSION_NONE);
  Mat_VarWrite(mat, vm, MAT_COMPRESSION_NONE);
  Mat_VarFree(vx);
  Mat_VarFree(vm);
  Mat_Close(mat);
}

class MatVersions : public DataFiles, public ::testing::WithParamInterface<mat_ft> {};

TEST_P(MatVersions, VectorsAndMatrixColumnsAreRead) {
  const std::string p = (dir_ / "d.mat").string();
  WriteMat(p, GetParam());
  const Experiment e = ExperimentFromMat(p, {"x", "m:2"}, {"m:1"});
  ASSERT_EQ(e.samples(), 4);
  EXPECT_EQ(e.u(3, 0), 4.0);
  EXPECT_EQ(e.u(1, 1), 0.6);
  EXPECT_EQ(e.y(2, 0), 30.0);
}

TEST_P(MatVersions, UnknownVariableIsNamedWithTheAvailableOnes) {
  const std::string p = (dir_ / "d.mat").string();
  WriteMat(p, GetParam());
  EXPECT_THAT(ErrorOf([&] { ExperimentFromMat(p, {"u"}, {"x"}); }),
              AllOf(HasSubstr(p), HasSubstr("no variable 'u'"), HasSubstr("x"), HasSubstr("m")));
  EXPECT_THAT(ErrorOf([&] { ExperimentFromMat(p, {"m"}, {"x"}); }), HasSubstr("name a column"));
  EXPECT_THAT(ErrorOf([&] { ExperimentFromMat(p, {"m:3"}, {"x"}); }), HasSubstr("has 2 columns"));
}

INSTANTIATE_TEST_SUITE_P(V5AndV73, MatVersions, ::testing::Values(MAT_FT_MAT5, MAT_FT_MAT73),
                         [](const auto& p) { return p.param == MAT_FT_MAT5 ? "v5" : "v73"; });

TEST_F(DataFiles, NotAMatFileIsAnError) {
  const std::string p = Write("bad.mat", "hello");
  EXPECT_THAT(ErrorOf([&] { ExperimentFromMat(p, {"x"}, {"y"}); }),
              HasSubstr("cannot open as a MATLAB"));
}

TEST(Dataset, ExperimentsStayApartAndSizesAreChecked) {
  Dataset d(0.1, {{"u", "us"}}, {{"y", "rad/s"}});
  d.Add({"a", Eigen::MatrixXd::Ones(5, 1), Eigen::MatrixXd::Zero(5, 1), 0.0, ""});
  d.Add({"b", Eigen::MatrixXd::Ones(3, 1), Eigen::MatrixXd::Zero(3, 1), 0.0, ""});
  EXPECT_EQ(d.experiments().size(), 2u);
  EXPECT_EQ(d.TotalSamples(), 8);
  EXPECT_THROW(d.Add({"c", Eigen::MatrixXd::Ones(3, 2), Eigen::MatrixXd::Zero(3, 1), 0.0, ""}),
               InputError);
  Eigen::MatrixXd bad = Eigen::MatrixXd::Zero(3, 1);
  bad(1, 0) = std::nan("");
  EXPECT_THROW(d.Add({"d", Eigen::MatrixXd::Ones(3, 1), bad, 0.0, ""}), InputError);
}

TEST(Dataset, DecimateAveragesBlocks) {
  Dataset d(0.1, {{"u", ""}}, {{"y", ""}});
  Eigen::MatrixXd u(6, 1), y(6, 1);
  u << 1, 3, 5, 7, 9, 11;
  y << 0, 2, 4, 6, 8, 10;
  d.Add({"a", u, y, 0.0, ""});
  const Dataset r = d.Decimate(2);
  EXPECT_DOUBLE_EQ(r.sample_time_s(), 0.2);
  ASSERT_EQ(r.experiments()[0].samples(), 3);
  EXPECT_EQ(r.experiments()[0].u(1, 0), 6.0);
  EXPECT_EQ(r.experiments()[0].y(2, 0), 9.0);
}

TEST(Dataset, SplitByFractionKeepsEveryExperimentInBothParts) {
  Dataset d(0.1, {{"u", ""}}, {{"y", ""}});
  d.Add({"a", Eigen::MatrixXd::Ones(10, 1), Eigen::MatrixXd::Zero(10, 1), 0.0, ""});
  d.Add({"b", Eigen::MatrixXd::Ones(20, 1), Eigen::MatrixXd::Zero(20, 1), 0.0, ""});
  const auto [head, tail] = d.SplitByFraction(0.5);
  EXPECT_EQ(head.experiments()[1].samples(), 10);
  EXPECT_EQ(tail.experiments()[1].samples(), 10);
  EXPECT_DOUBLE_EQ(tail.experiments()[1].start_time_s, 1.0);
}

TEST_F(DataFiles, ManifestSplitsExperimentsByRole) {
  Write("e1.csv", kGood);
  Write("v1.csv", kGood);
  const std::string m = Write(
      "dataset.yaml",
      "format: ugv-dataset\nversion: 1\nsample_time_s: 0.1\ntime_column: time_s\n"
      "inputs: [{name: pwm_left_us, unit: us}, {name: pwm_right_us, unit: us}]\n"
      "outputs: [{name: omega_left_rad_s, unit: rad/s}, {name: omega_right_rad_s, unit: rad/s}]\n"
      "experiments:\n  - {name: e1, file: e1.csv, role: estimation}\n"
      "  - {name: v1, file: v1.csv, role: validation}\n");
  const RoleSplit s = LoadManifestData(m);
  EXPECT_EQ(s.estimation.experiments().size(), 1u);
  EXPECT_EQ(s.validation.experiments().size(), 1u);
  EXPECT_EQ(s.estimation.inputs()[1].unit, "us");
  EXPECT_EQ(s.validation.experiments()[0].name, "v1");
}

TEST_F(DataFiles, ManifestErrorsNameTheEntry) {
  Write("e1.csv", kGood);
  const std::string head =
      "format: ugv-dataset\nversion: 1\nsample_time_s: 0.1\n"
      "inputs: [{name: pwm_left_us}]\noutputs: [{name: omega_left_rad_s}]\n";
  EXPECT_THAT(ErrorOf([&] {
                LoadManifest(Write(
                    "m1.yaml", head + "experiments:\n  - {name: e1, file: e1.csv, role: test}\n"));
              }),
              AllOf(HasSubstr("experiments[0].role"), HasSubstr("'test'")));
  EXPECT_THAT(
      ErrorOf([&] {
        LoadManifest(Write(
            "m2.yaml", head + "experiments:\n  - {name: e1, file: nope.csv, role: estimation}\n"));
      }),
      HasSubstr("nope.csv' not found"));
  EXPECT_THAT(ErrorOf([&] { LoadManifest(Write("m3.yaml", head + "experimens: []\n")); }),
              HasSubstr("missing key 'experiments'"));
  EXPECT_THAT(
      ErrorOf([&] { LoadManifest(Write("m4.yaml", "format: ugv-dataset\nversion: [1\n")); }),
      HasSubstr("YAML syntax error"));
  const std::string speed =
      "format: ugv-dataset\nversion: 1\nsample_time_s: 0.1\ninputs: [{name: pwm_left_us}]\n"
      "outputs: [{name: omega_left_rad_s, quantity: speed}]\n"
      "experiments:\n  - {name: e1, file: e1.csv, role: estimation}\n";
  EXPECT_THAT(ErrorOf([&] { LoadManifest(Write("m5.yaml", speed)); }),
              AllOf(HasSubstr("outputs[0]"), HasSubstr("quantity 'speed'"), HasSubstr("position")));
}

TEST_F(DataFiles, ManifestQuantityOfAChannelRoundTrips) {
  Write("e1.csv", kGood);
  const std::string m =
      Write("dataset.yaml",
            "format: ugv-dataset\nversion: 1\nsample_time_s: 0.1\ntime_column: time_s\n"
            "inputs: [{name: pwm_left_us, unit: us}]\n"
            "outputs: [{name: omega_left_rad_s, unit: rad, quantity: position}]\n"
            "experiments:\n  - {name: e1, file: e1.csv, role: estimation}\n");
  Manifest man = LoadManifest(m);
  EXPECT_EQ(man.outputs[0].quantity, "position");
  EXPECT_EQ(man.inputs[0].quantity, "");
  const std::string copy = (dir_ / "copy.yaml").string();
  WriteManifest(copy, man);
  EXPECT_EQ(LoadManifest(copy).outputs[0].quantity, "position");
}

TEST(DefaultDataset, HasTheRequiredShape) {
  const RoleSplit s =
      LoadManifestData(std::string(UGV_SOURCE_DIR) + "/data/devastator/dataset.yaml");
  EXPECT_GE(s.estimation.experiments().size(), 8u);
  EXPECT_GE(s.validation.experiments().size(), 3u);
  bool val_const = false, val_joy = false;
  for (const auto& e : s.validation.experiments()) {
    val_const |= e.kind == "constant-pwm";
    val_joy |= e.kind == "joystick";
    EXPECT_GE(e.samples(), 2000);
  }
  EXPECT_TRUE(val_const && val_joy);
}

}  // namespace
}  // namespace ugv
