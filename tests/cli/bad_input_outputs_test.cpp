// Outputs under bad input and faults (docs/cli.md, "Output files"): an output is
// never one of the inputs, a dataset directory is swapped in whole, an existing
// output survives an interruption (the partial result goes beside it), and a
// file where a directory is wanted is named with its flag.

#include <arpa/inet.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "cli_util.h"

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using namespace ugv::testing_cli;

const std::string kSource = UGV_SOURCE_DIR;

// Every file under `dir` with its contents.
std::map<std::string, std::string> Snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = Slurp(e.path());
  return files;
}

// Entries that a writer left behind (".NAME.tmp-...") in `dir` and its
// subdirectories one level down (the outputs; not the firmware's storage).
std::vector<std::string> Temporaries(const fs::path& dir) {
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().filename().string().find(".tmp") != std::string::npos)
      left.push_back(e.path().string());
    if (!e.is_directory() || e.path().filename() == "storage") continue;
    for (const auto& f : fs::directory_iterator(e.path()))
      if (f.path().filename().string().find(".tmp") != std::string::npos)
        left.push_back(f.path().string());
  }
  return left;
}

// A small twin recording: 2 constant-PWM experiments (estimation, validation).
fs::path SmallDataset(const fs::path& dir, const std::string& experiments = "1,1,0,0") {
  const fs::path d = dir / "data";
  const Result r =
      RunUgv("record --out " + d.string() + " --samples 50 --experiments " + experiments);
  EXPECT_EQ(r.status, 0) << r.err;
  return d;
}

fs::path WriteFile(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
  return p;
}

// Row 8: Ctrl-C during `record --force` over a dataset: exit 130, the old dataset
// intact, no temporaries.
TEST(BadInputOutputs, InterruptedRecordKeepsTheOldDataset) {
  const fs::path dir = Scratch("out_record_sigint");
  const fs::path d = SmallDataset(dir);
  const auto before = Snapshot(d);
  UgvProcess p({"record", "--out", d.string(), "--force", "--samples", "1000000", "--experiments",
                "1,0,0,1"},
               dir);
  ASSERT_TRUE(WaitFor([&] { return Catches(p.pid(), SIGINT); }, 30.0));
  ASSERT_EQ(kill(p.pid(), SIGINT), 0);
  EXPECT_EQ(p.Wait(60.0), 130) << p.err();
  EXPECT_EQ(Lines(p.err()), 1) << p.err();
  EXPECT_THAT(p.err(),
              HasSubstr("interrupted: nothing written (--out " + d.string() + " is kept)"));
  EXPECT_EQ(Snapshot(d), before);
  EXPECT_THAT(Temporaries(dir), ::testing::IsEmpty());
}

// A UDP port on loopback that is free now.
int FreeUdpPort() {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  close(fd);
  return ntohs(a.sin_port);
}

// `ugv-firmware` on the twin with a calibrated magnetometer, until destroyed.
class Firmware {
 public:
  Firmware(const fs::path& dir, int fw_port, int gcs_port) {
    fs::create_directories(dir / "storage");
    std::ofstream(dir / "storage" / "mag_calibration.json")
        << R"({"hard_iron_ut":[11.0,-7.0],"soft_iron_correction":[0.911780,-0.070137,-0.070137,)"
        << R"(1.102152],"field_ut":22.955})";
    std::vector<std::string> args = {std::string(UGV_BIN_DIR) + "/ugv-firmware",
                                     "--udp-local",
                                     "127.0.0.1:" + std::to_string(fw_port),
                                     "--udp-remote",
                                     "127.0.0.1:" + std::to_string(gcs_port),
                                     "--storage",
                                     (dir / "storage").string(),
                                     "--shell-port",
                                     "0",
                                     "--no-terminal"};
    pid_ = fork();
    if (pid_ == 0) {
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      if (!freopen((dir / "firmware.log").c_str(), "w", stdout) ||
          !freopen((dir / "firmware.log").c_str(), "a", stderr) ||
          !freopen("/dev/null", "r", stdin))
        _exit(127);
      execv(argv[0], argv.data());
      _exit(127);
    }
  }
  ~Firmware() {
    kill(pid_, SIGTERM);
    if (!WaitFor([&] { return waitpid(pid_, nullptr, WNOHANG) == pid_; }, 10.0)) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }

 private:
  pid_t pid_ = -1;
};

// Row 8: Ctrl-C during `record --firmware --force` over a dataset: the old dataset is
// intact, the complete experiments go beside it (DIR.partial), exit 130.
TEST(BadInputOutputs, InterruptedFirmwareRecordKeepsTheOldDataset) {
  if (!fs::exists(fs::path(UGV_BIN_DIR) / "ugv-firmware")) GTEST_SKIP() << "no ugv-firmware built";
  const fs::path dir = Scratch("out_record_fw_sigint");
  const fs::path d = SmallDataset(dir);
  const auto before = Snapshot(d);
  const int fw_port = FreeUdpPort(), gcs_port = FreeUdpPort();
  Firmware fw(dir, fw_port, gcs_port);
  UgvProcess p({"record", "--firmware", "--udp-local", "127.0.0.1:" + std::to_string(gcs_port),
                "--udp-remote", "127.0.0.1:" + std::to_string(fw_port), "--samples", "20",
                "--experiments", "3,0,0,0", "--force", "--out", d.string()},
               dir);
  ASSERT_TRUE(WaitFor([&] { return p.err().find("const_01 done") != std::string::npos; }, 60.0))
      << p.err();
  ASSERT_EQ(kill(p.pid(), SIGINT), 0);
  EXPECT_EQ(p.Wait(60.0), 130) << p.err();
  EXPECT_EQ(Snapshot(d), before);
  const fs::path partial = dir / "data.partial";
  EXPECT_THAT(p.err(), HasSubstr("the complete experiments are written to " + partial.string() +
                                 "; --out " + d.string() + " is kept"));
  EXPECT_TRUE(fs::exists(partial / "const_01.csv"));
  EXPECT_THAT(Slurp(partial / "dataset.yaml"), HasSubstr("complete: false"));
  EXPECT_THAT(Temporaries(dir), ::testing::IsEmpty());
}

// Row 8: `record --force` replaces the whole dataset: no CSV of the old one is left
// under the new dataset.yaml.
TEST(BadInputOutputs, RecordForceReplacesTheWholeDataset) {
  const fs::path dir = Scratch("out_record_force");
  const fs::path d = SmallDataset(dir, "2,1,1,1");
  ASSERT_TRUE(fs::exists(d / "joystick_01.csv"));
  const Result r =
      RunUgv("record --out " + d.string() + " --force --samples 50 --experiments 1,1,0,0");
  ASSERT_EQ(r.status, 0) << r.err;
  std::vector<std::string> csvs;
  for (const auto& e : fs::directory_iterator(d))
    if (e.path().extension() == ".csv") csvs.push_back(e.path().filename().string());
  EXPECT_EQ(csvs.size(), 2u) << ::testing::PrintToString(csvs);
  EXPECT_FALSE(fs::exists(d / "joystick_01.csv"));
  EXPECT_THAT(Temporaries(dir), ::testing::IsEmpty());
}

// Row 8: a dataset directory is replaced as a whole, so one holding other files
// is refused before the recording (nothing of it would survive the swap).
TEST(BadInputOutputs, DatasetOutputHoldingOtherFilesIsRefused) {
  const fs::path dir = Scratch("out_record_other");
  const fs::path d = SmallDataset(dir);
  WriteFile(d / "notes.txt", "mine");
  const auto before = Snapshot(d);
  ExpectOneLineError(RunUgv("record --out " + d.string() + " --force --samples 50"), 1,
                     "holds notes.txt, which is not part of the dataset there");
  EXPECT_EQ(Snapshot(d), before);
  // Without a dataset: only a new or empty directory takes one.
  const fs::path plain = dir / "plain";
  fs::create_directories(plain);
  WriteFile(plain / "mine.csv", "a\n1\n");
  ExpectOneLineError(RunUgv("record --out " + plain.string() + " --samples 50"), 1,
                     "is not empty and holds no dataset.yaml");
  EXPECT_EQ(Slurp(plain / "mine.csv"), "a\n1\n");
}

// Row 8: `generate --force` goes through the same writer: the dataset is replaced whole.
TEST(BadInputOutputs, GenerateForceReplacesTheWholeDataset) {
  const fs::path dir = Scratch("out_generate");
  const std::string base =
      "generate positioning --estimation-samples 100 --validation-samples "
      "100 --out " +
      (dir / "pos").string();
  ASSERT_EQ(RunUgv(base + " --estimation-experiments 2").status, 0);
  ASSERT_TRUE(fs::exists(dir / "pos" / "multisine_02.csv"));
  const Result again = RunUgv(base + " --estimation-experiments 1");
  ExpectOneLineError(again, 1, "a dataset already exists there");
  const Result r = RunUgv(base + " --estimation-experiments 1 --force");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_FALSE(fs::exists(dir / "pos" / "multisine_02.csv"));
  EXPECT_TRUE(fs::exists(dir / "pos" / "multisine_01.csv"));
  EXPECT_THAT(Temporaries(dir), ::testing::IsEmpty());
}

// Row 8: an import whose --out is (or holds) its own source is refused.
TEST(BadInputOutputs, ImportIntoItsSourceIsRefused) {
  const fs::path dir = Scratch("out_import");
  const fs::path storage = dir / "storage";
  fs::create_directories(storage);
  WriteFile(storage / "log.bin", "x");
  const Result r = RunUgv("import firmware-logs " + storage.string() + " --out " +
                          storage.string() + " --force");
  ExpectOneLineError(r, 1, "--out " + storage.string() + ": the same file as STORAGE_DIR");
  EXPECT_EQ(Slurp(storage / "log.bin"), "x");
}

// Row 9: identify --out the manifest, an experiment CSV, or a link to it.
TEST(BadInputOutputs, IdentifyRefusesAnOutputThatIsItsData) {
  const fs::path dir = Scratch("out_identify_same");
  const fs::path d = SmallDataset(dir);
  const auto before = Snapshot(d);
  const std::string manifest = (d / "dataset.yaml").string();
  ExpectOneLineError(RunUgv("identify --data " + manifest + " --model arx --out " + manifest), 1,
                     "--out " + manifest + ": the same file as --data " + manifest);
  const std::string csv = (d / "const_01.csv").string();
  ExpectOneLineError(RunUgv("identify --data " + manifest + " --model arx --out " + csv), 1,
                     "--out " + csv + ": the same file as --data " + csv);
  fs::create_symlink(manifest, dir / "link.json");
  ExpectOneLineError(
      RunUgv("identify --data " + manifest + " --model arx --out " + (dir / "link.json").string()),
      1, "the same file as --data");
  EXPECT_EQ(Snapshot(d), before);
}

// Row 9: replay-controller --in X --out X.
TEST(BadInputOutputs, ReplayControllerRefusesOutEqualToIn) {
  const fs::path dir = Scratch("out_replay");
  const fs::path in = WriteFile(dir / "in.csv", "x_m,y_m\n0,0\n");
  const Result r = RunUgv("replay-controller --controller smc --in " + in.string() + " --out " +
                          (dir / "." / "in.csv").string());
  ExpectOneLineError(r, 1, "the same file as --in " + in.string());
  EXPECT_THAT(r.err, HasSubstr("--out "));
  EXPECT_EQ(Slurp(in), "x_m,y_m\n0,0\n");
}

// Row 9: tune --bounds B --out B and --mission M.yaml --out M.yaml (also in a list).
TEST(BadInputOutputs, TuneRefusesAnOutputThatIsAnInput) {
  const fs::path dir = Scratch("out_tune_same");
  const fs::path bounds = WriteFile(dir / "b.yaml", "bounds: {}\n");
  ExpectOneLineError(
      RunUgv("tune --controller smc --bounds " + bounds.string() + " --out " + bounds.string()), 1,
      "--out " + bounds.string() + ": the same file as --bounds " + bounds.string());
  EXPECT_EQ(Slurp(bounds), "bounds: {}\n");
  const fs::path mission =
      WriteFile(dir / "m.yaml", "version: 1\nstart: {x_m: 0, y_m: 0}\ngoal: {x_m: 1, y_m: 0}\n");
  const std::string text = Slurp(mission);
  ExpectOneLineError(RunUgv("tune --controller smc --mission obstacles," + mission.string() +
                            " --out " + mission.string()),
                     1, "the same file as --mission " + mission.string());
  ExpectOneLineError(
      RunUgv("tune --controller smc --held-out " + mission.string() + " --out " + mission.string()),
      1, "the same file as --held-out");
  EXPECT_EQ(Slurp(mission), text);
}

// Row 10: Ctrl-C in identify with an existing model as --out: the model is kept, the
// partial one goes beside it and the message says where.
TEST(BadInputOutputs, InterruptedIdentifyKeepsAnExistingModel) {
  const fs::path dir = Scratch("out_identify_sigint");
  const fs::path model = WriteFile(dir / "m.json", "{\"the\": \"good model\"}\n");
  UgvProcess p({"identify", "--data", kSource + "/data/devastator/dataset.yaml", "--nonlinearity",
                "sigmoidnet", "--units", "40", "--na", "2", "--nb", "2", "--nk", "1", "--focus",
                "simulation", "--max-iterations", "500", "--out", model.string()},
               dir);
  ASSERT_TRUE(WaitFor([&] { return Catches(p.pid(), SIGINT); }, 60.0));
  ASSERT_EQ(kill(p.pid(), SIGINT), 0);
  EXPECT_EQ(p.Wait(300.0), 130) << p.err();
  EXPECT_EQ(Slurp(model), "{\"the\": \"good model\"}\n");
  const fs::path partial = dir / "m.partial.json";
  EXPECT_TRUE(fs::exists(partial));
  EXPECT_THAT(p.err(), HasSubstr("interrupted: the best model so far was written to " +
                                 partial.string() + " (--out " + model.string() + " is kept)"));
  EXPECT_THAT(Temporaries(dir), ::testing::IsEmpty());
}

// Row 10: the same for tune: its start values never replace an existing settings file.
TEST(BadInputOutputs, InterruptedTuneKeepsAnExistingSettingsFile) {
  const fs::path dir = Scratch("out_tune_sigint");
  const fs::path out = WriteFile(dir / "s.yaml", "# the good settings\n");
  UgvProcess p({"tune", "--controller", "smc", "--mission", "obstacles", "--held-out",
                "obstacle-free", "--runs", "20", "--population", "5", "--generations", "100000",
                "--threads", "1", "--out", out.string()},
               dir);
  ASSERT_TRUE(WaitFor([&] { return p.err().find("generation 1/") != std::string::npos; }, 120.0))
      << p.err();
  ASSERT_EQ(kill(p.pid(), SIGINT), 0);
  EXPECT_EQ(p.Wait(120.0), 130) << p.err();
  EXPECT_EQ(Slurp(out), "# the good settings\n");
  const fs::path partial = dir / "s.partial.yaml";
  EXPECT_TRUE(fs::exists(partial));
  EXPECT_THAT(p.err(), HasSubstr(partial.string() + " holds the best of the"));
  EXPECT_THAT(p.err(), HasSubstr("(--out " + out.string() + " is kept)"));
  EXPECT_THAT(Temporaries(dir), ::testing::IsEmpty());
}

// A file where an output directory is wanted is named with its flag.
TEST(BadInputOutputs, OutputDirectoryThatIsAFileIsNamed) {
  const fs::path dir = Scratch("out_notdir");
  const fs::path file = WriteFile(dir / "file", "keep");
  const std::string f = file.string();
  ExpectOneLineError(RunUgv("sitl --mission real --controller smc --out " + f), 1,
                     "--out " + f + ": is not a directory");
  ExpectOneLineError(RunUgv("simulate --mission obstacle-free --controller smc --out " + f), 1,
                     "--out " + f + ": is not a directory");
  ExpectOneLineError(RunUgv("compare --mission obstacle-free --controllers smc,pid --out " + f), 1,
                     "--out " + f + ": is not a directory");
  ExpectOneLineError(RunUgv("record --samples 50 --out " + f), 1, f + ": is not a directory");
  EXPECT_EQ(Slurp(file), "keep");
  EXPECT_THAT(RunUgv("sitl --mission real --controller smc --out " + f).err,
              Not(HasSubstr("filesystem error")));
}

// Two missions whose names sanitise to one stem: the error names the mission that
// owns the files (from STEM_mission.yaml) and the new one.
TEST(BadInputOutputs, StemCollisionNamesTheOwner) {
  const fs::path dir = Scratch("out_stem");
  const std::string start = "version: 1\nstart: {x_m: 0, y_m: 0}\n";
  const fs::path first = WriteFile(dir / "a.yaml", start + "name: a/b\ngoal: {x_m: 1, y_m: 0}\n");
  const fs::path second = WriteFile(dir / "b.yaml", start + "name: a:b\ngoal: {x_m: 0, y_m: 1}\n");
  const std::string out = (dir / "out").string();
  ASSERT_EQ(RunUgv("simulate --mission " + first.string() + " --out " + out).status, 0);
  const std::string before = Slurp(dir / "out" / "a_b_smc.csv");
  const Result r = RunUgv("simulate --mission " + second.string() + " --out " + out);
  ExpectOneLineError(r, 1, "of mission 'a/b' (see");
  EXPECT_THAT(r.err, HasSubstr("mission 'a:b' has the same file stem"));
  EXPECT_EQ(Slurp(dir / "out" / "a_b_smc.csv"), before);
}

}  // namespace
