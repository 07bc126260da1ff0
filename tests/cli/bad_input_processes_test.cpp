// Bad input and faults across whole processes: a second ugv-firmware on a storage
// in use, `ugv sitl` killed (kill -9) or hung up (SIGHUP) with its children
// running, and firmware logs that are not the firmware's (`ugv import
// firmware-logs`).

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "cli_util.h"
#include "ugv/sysid/data/firmware_log_format.h"

namespace ugv::testing_cli {
namespace {

/// A free UDP port of the loopback interface (bound, read back and released).
int FreePort() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof(a));
  socklen_t len = sizeof(a);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

/// The command line of a ugv-firmware on `storage` with ports of its own, no shell.
std::vector<std::string> FirmwareArgs(const fs::path& storage) {
  return {std::string(UGV_BIN_DIR) + "/ugv-firmware",
          "--storage",
          storage.string(),
          "--udp-local",
          "127.0.0.1:" + std::to_string(FreePort()),
          "--udp-remote",
          "127.0.0.1:" + std::to_string(FreePort()),
          "--shell-port",
          "-1",
          "--no-terminal"};
}

using Program = ChildProgram;

Result RunProgram(const std::vector<std::string>& argv, const fs::path& dir) {
  Program p(argv, dir);
  const int status = p.Wait(20.0);
  return {status, "", p.err()};
}

/// The children of `pid` by name (/proc/N/stat's parent field, /proc/N/comm).
std::map<std::string, pid_t> ChildrenOf(pid_t pid) {
  std::map<std::string, pid_t> out;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::string stat = Slurp(e.path() / "stat");
    const std::size_t rp = stat.rfind(')');
    if (rp == std::string::npos) continue;
    std::istringstream fields(stat.substr(rp + 2));
    std::string state;
    long ppid = 0;
    fields >> state >> ppid;
    if (ppid != pid) continue;
    std::string comm = Slurp(e.path() / "comm");
    if (!comm.empty() && comm.back() == '\n') comm.pop_back();
    out[comm] = static_cast<pid_t>(std::stol(name));
  }
  return out;
}

/// Whether `pid` has ended: gone, or a zombie waiting for whoever adopted it.
bool Ended(pid_t pid) {
  const std::string stat = Slurp("/proc/" + std::to_string(pid) + "/stat");
  const std::size_t rp = stat.rfind(')');
  return rp == std::string::npos || stat.compare(rp + 2, 1, "Z") == 0;
}

// --- One firmware per storage. ---

TEST(BadInputProcesses, ASecondFirmwareOnAStorageInUseExitsOneNamingTheHolder) {
  const fs::path dir = Scratch("fw_lock");
  const fs::path storage = dir / "storage";
  fs::create_directories(dir / "first");
  fs::create_directories(dir / "second");
  Program first(FirmwareArgs(storage), dir / "first");
  const std::string holder = std::to_string(first.pid()) + "\n";
  ASSERT_TRUE(WaitFor([&] { return Slurp(storage / ".lock") == holder; }, 10.0)) << first.err();

  const Result second = RunProgram(FirmwareArgs(storage), dir / "second");
  EXPECT_EQ(second.status, 1) << second.err;
  EXPECT_EQ(second.err, "ugv-firmware: error: storage '" + storage.string() +
                            "' is in use by another firmware (pid " + std::to_string(first.pid()) +
                            ")\n");
  // The first one is untouched: still running, its logs its own.
  ASSERT_TRUE(WaitFor([&] { return fs::exists(storage / "sensors_0001.csv"); }, 10.0));
  EXPECT_FALSE(Ended(first.pid()));
  ASSERT_EQ(kill(first.pid(), SIGTERM), 0);
  EXPECT_EQ(first.Wait(10.0), 0) << first.err();
  const std::string log = Slurp(storage / "sensors_0001.csv");
  EXPECT_EQ(log.rfind(kFirmwareSensorLogHeader, 0), 0u);
  EXPECT_EQ(log.find("time_s", 1), std::string::npos) << "one header";
  EXPECT_FALSE(fs::exists(storage / "sensors_0002.csv"));
}

TEST(BadInputProcesses, SighupStopsTheFirmwareCleanly) {
  const fs::path dir = Scratch("fw_hup");
  Program fw(FirmwareArgs(dir / "storage"), dir);
  ASSERT_TRUE(WaitFor([&] { return Catches(fw.pid(), SIGHUP); }, 10.0)) << fw.err();
  ASSERT_EQ(kill(fw.pid(), SIGHUP), 0);
  EXPECT_EQ(fw.Wait(10.0), 0) << fw.err();
  EXPECT_NE(fw.err().find("ugv-firmware: stopped"), std::string::npos) << fw.err();
}

// --- `ugv sitl`: its children end with it. ---

/// `ugv sitl` on the real mission in DIR/out, once its firmware and companion run and
/// handle their stop signal.
pid_t StartSitl(UgvProcess& p, std::map<std::string, pid_t>* children) {
  EXPECT_TRUE(WaitFor(
      [&] {
        *children = ChildrenOf(p.pid());
        // Both run, and handle SIGTERM (a signal before that would kill them outright).
        return children->count("ugv-firmware") && children->count("ugv-companion") &&
               Catches(children->at("ugv-firmware"), SIGTERM) &&
               Catches(children->at("ugv-companion"), SIGTERM);
      },
      30.0))
      << p.err();
  return p.pid();
}

TEST(BadInputProcesses, KillingSitlWithSignal9EndsTheFirmwareAndTheCompanion) {
  const fs::path dir = Scratch("sitl_kill9");
  const fs::path out = dir / "out";
  UgvProcess p({"sitl", "--no-plots", "--mission", "real", "--out", out.string()}, dir);
  std::map<std::string, pid_t> children;
  StartSitl(p, &children);
  ASSERT_EQ(children.size(), 2u);
  ASSERT_EQ(kill(p.pid(), SIGKILL), 0);
  EXPECT_EQ(p.Wait(10.0), 128 + SIGKILL);
  for (const auto& child : children) {
    const pid_t pid = child.second;
    EXPECT_TRUE(WaitFor([pid] { return Ended(pid); }, 10.0)) << child.first << " outlived ugv sitl";
  }
  // The firmware was stopped (SIGTERM), not killed: it said so in its log.
  EXPECT_NE(Slurp(out / "firmware.log").find("ugv-firmware: stopped"), std::string::npos)
      << Slurp(out / "firmware.log");
}

TEST(BadInputProcesses, SighupStopsSitlAsSigtermDoes) {
  const fs::path dir = Scratch("sitl_hup");
  const fs::path out = dir / "out";
  UgvProcess p({"sitl", "--no-plots", "--mission", "real", "--out", out.string()}, dir);
  std::map<std::string, pid_t> children;
  StartSitl(p, &children);
  ASSERT_TRUE(WaitFor([&] { return Catches(p.pid(), SIGHUP); }, 10.0));
  ASSERT_EQ(kill(p.pid(), SIGHUP), 0);
  EXPECT_EQ(p.Wait(20.0), 128 + SIGHUP) << p.err();
  EXPECT_NE(p.err().find("ugv sitl: interrupted: stopped the companion and the firmware"),
            std::string::npos)
      << p.err();
  for (const auto& [name, pid] : children) EXPECT_TRUE(Ended(pid)) << name;
  EXPECT_TRUE(fs::exists(out / "firmware.log")) << "the logs are kept";
  EXPECT_TRUE(fs::exists(out / "companion.log"));
}

// --- `ugv import firmware-logs`: logs that are not the firmware's. ---

void WriteSensorLog(const fs::path& path) {
  std::ofstream s(path);
  s << kFirmwareSensorLogHeader;
  for (int k = 0; k < 400; ++k)
    s << k / 100.0 << ",0,0,1.0,1.0,0,0,0,0,0,9.81,20,0,-40,0,7,0,0,0,0,0\n";
}

void WriteActuationLog(const fs::path& path, const std::string& state) {
  std::ofstream a(path);
  a << kFirmwareActuationLogHeader;
  for (int k = 0; k < 400; ++k) a << k / 100.0 << ",1200.0,1200.0," << state << ",1\n";
}

TEST(BadInputProcesses, ImportRefusesAnUnknownFirmwareState) {
  const fs::path dir = Scratch("import_state");
  fs::create_directories(dir / "storage");
  WriteSensorLog(dir / "storage/sensors_0001.csv");
  WriteActuationLog(dir / "storage/actuation_0001.csv", "SYS_BOGUS");
  const Result r = RunUgv("import firmware-logs " + (dir / "storage").string() + " --out " +
                          (dir / "out").string());
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_EQ(r.err, "ugv import: error: " + (dir / "storage/actuation_0001.csv").string() +
                       ":2: column 'state': 'SYS_BOGUS' is not a firmware state (SYS_INIT, "
                       "SYS_STARTUP, SYS_SAFE, SYS_RUN_AUTO, SYS_RUN_MANUAL, SYS_CALIBRATING, "
                       "SYS_FAILSAFE_LINK, SYS_FAILSAFE_SENSOR, SYS_FAILSAFE_STORAGE)\n");
  EXPECT_FALSE(fs::exists(dir / "out/dataset.yaml")) << "no dataset from a bad log";
}

TEST(BadInputProcesses, ImportRefusesADatasetCsvNamedLikeASensorLog) {
  const fs::path dir = Scratch("import_header");
  fs::create_directories(dir / "storage");
  fs::copy_file(fs::path(UGV_SOURCE_DIR) / "data/devastator/const_01.csv",
                dir / "storage/sensors_0001.csv");
  WriteActuationLog(dir / "storage/actuation_0001.csv", "SYS_RUN_MANUAL");
  const Result r = RunUgv("import firmware-logs " + (dir / "storage").string() + " --out " +
                          (dir / "out").string());
  EXPECT_EQ(r.status, 1) << r.err;
  std::string header = kFirmwareSensorLogHeader;
  header.pop_back();  // the newline
  EXPECT_EQ(r.err, "ugv import: error: " + (dir / "storage/sensors_0001.csv").string() +
                       ":1: not a firmware sensor log: the header must be '" + header + "'\n");
  EXPECT_FALSE(fs::exists(dir / "out/dataset.yaml"));
  EXPECT_TRUE(fs::exists(dir / "storage/sensors_0001.csv")) << "the input is left alone";
}

TEST(BadInputProcesses, ImportReadsLogsWithKnownStatesAndTheFirmwaresHeaders) {
  const fs::path dir = Scratch("import_ok");
  fs::create_directories(dir / "storage");
  WriteSensorLog(dir / "storage/sensors_0001.csv");
  WriteActuationLog(dir / "storage/actuation_0001.csv", "SYS_RUN_MANUAL");
  const Result r = RunUgv("import firmware-logs " + (dir / "storage").string() + " --out " +
                          (dir / "out").string());
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "out/dataset.yaml")) << r.out;
}

}  // namespace
}  // namespace ugv::testing_cli
