// Robustness: a flood of garbage and valid frames over loopback, heap
// allocations in the real-time loops, a kill -9 of the logger, and the
// command-line contract of the ugv-firmware program.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <pthread.h>
#include <signal.h>
#include <sys/wait.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <new>
#include <sstream>

#include "rig.h"
#include "ugv/core/rng.h"

// Counting allocations made by the sensing and actuation threads. The thread
// name is looked up only while counting is enabled.
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_loop_allocations{0};

void CountIfLoopThread() {
  if (!g_counting.load(std::memory_order_relaxed)) return;
  char name[16] = {};
  pthread_getname_np(pthread_self(), name, sizeof(name));
  if (std::strcmp(name, "sensing") == 0 || std::strcmp(name, "actuation") == 0) {
    g_loop_allocations.fetch_add(1);
  }
}
}  // namespace

// GCC sees free() in the replaced delete and, inlining the replaced new, takes it
// for a mismatch; here both sides use malloc/free on purpose.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  CountIfLoopThread();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  CountIfLoopThread();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace ugv::firmware {
namespace {

namespace mav = ugv::mavlink;
using testing::Rig;
using testing::WaitUntil;

TEST(FirmwareRealtime, NoHeapAllocationInSensingAndActuationLoopsAfterStartup) {
  // This test is about allocations, not the failsafe: a long link timeout keeps a
  // scheduling stall on a loaded machine (ctest runs tests in parallel) from ending
  // manual mode mid-window.
  FirmwareOptions fo;
  fo.link_timeout_s = 10.0;
  Rig rig("alloc", fo);
  rig.StartHeartbeats();
  ASSERT_TRUE(rig.fw().Arm().ok);
  ASSERT_TRUE(rig.fw().Request(FsmEvent::kSelectManual));
  mav::ManualControl mc;
  mc.x = 500;
  mc.r = 100;
  mc.target = 1;
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // start-up done
  const std::uint64_t seq0 = rig.fw().sensors().seq;
  g_loop_allocations.store(0);
  g_counting.store(true);
  for (int i = 0; i < 20; ++i) {
    rig.peer().Send(mc);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  g_counting.store(false);
  const std::uint64_t periods = rig.fw().sensors().seq - seq0;
  EXPECT_GE(periods, 80u) << "the sensing loop must have run during the window";
  EXPECT_NE(rig.fw().actuation().pwm_left_us, 0.0) << "the actuation loop drove the motors";
  EXPECT_EQ(g_loop_allocations.load(), 0);
}

TEST(FirmwareRobustness, FloodOfGarbageAndValidFramesDoesNotDelayTheLoops) {
  // 21 000 datagrams/s for 5 s: 3 of 4 random garbage (with magic bytes), 1 of 4
  // a valid frame (HEARTBEAT, MANUAL_CONTROL, unknown-id and bad-CRC variants).
  Rig rig("flood");
  testing::Peer flooder;
  flooder.set_target(rig.hal().socket().local_port());
  std::vector<std::vector<std::uint8_t>> valid;
  valid.push_back(flooder.Pack(mav::Heartbeat{}));
  mav::ManualControl mc;
  mc.target = 1;
  valid.push_back(flooder.Pack(mc));
  valid.push_back(flooder.Pack(testing::Command(999, 0)));  // unsupported -> ACK traffic too
  Rng rng(11);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  rig.fw().ResetJitterStats();
  const double rate_hz = 21000.0, duration_s = 5.0;
  const auto start = std::chrono::steady_clock::now();
  long sent = 0;
  std::array<std::uint8_t, 300> garbage{};
  while (true) {
    const double t =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (t >= duration_s) break;
    const long due = static_cast<long>(t * rate_hz);
    for (; sent < due; ++sent) {
      if (sent % 4 == 0) {
        flooder.SendRaw(valid[static_cast<std::size_t>(sent / 4) % valid.size()]);
      } else {
        const std::size_t n = 1 + static_cast<std::size_t>(rng.Uniform() * 280);
        for (std::size_t i = 0; i < n; ++i) {
          garbage[i] =
              rng.Uniform() < 0.05 ? mav::kMagicV2 : static_cast<std::uint8_t>(rng.Uniform() * 256);
        }
        flooder.SendRaw(std::span(garbage.data(), n));
      }
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const JitterStats j = rig.fw().sensing_jitter();
  const double act_max = rig.fw().actuation_max_period_us();
  std::printf(
      "flood: %ld datagrams in %.2f s (%.0f /s); sensing jitter p99 %.0f us, max %.0f us; "
      "actuation max period %.0f us; accepted %llu, bad checksum %llu\n",
      sent, elapsed, static_cast<double>(sent) / elapsed, j.p99_us, j.max_us, act_max,
      static_cast<unsigned long long>(rig.fw().link_stats().accepted),
      static_cast<unsigned long long>(rig.fw().parser_stats().bad_checksum));
  EXPECT_GE(static_cast<double>(sent) / elapsed, 20000.0);
  EXPECT_TRUE(rig.fw().running());
  EXPECT_GT(rig.fw().link_stats().accepted, 1000u);
  // Documented bound (docs/firmware.md): sensing-period deviation p99 below two
  // periods (20 ms) and no actuation period longer than half the link timeout
  // (250 ms), so the flood can never fake a link loss; the printed maxima are
  // the measured worst case (dominated by the shared machine, not the flood).
  EXPECT_LT(j.p99_us, 20000.0);
  EXPECT_LT(act_max, 250000.0);
  // Still answers afterwards (retrying like the MAVLink command protocol does,
  // as the flood's backlog of answers may still fill the socket buffers).
  int ack = -1;
  for (int attempt = 0; attempt < 3 && ack < 0; ++attempt) {
    rig.peer().Send(testing::Command(mav::kCmdComponentArmDisarm, 1));
    ack = rig.peer().WaitAck(mav::kCmdComponentArmDisarm, 1.5);
  }
  EXPECT_EQ(ack, mav::kResultAccepted);
}

TEST(FirmwareLogger, KillDashNineLeavesEveryFileReadableAndKeepsFlushedRecords) {
  const std::string dir = testing::TempDir("kill9");
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string bin = std::string(UGV_BIN_DIR) + "/ugv-firmware";
    ::execl(bin.c_str(), bin.c_str(), "--storage", dir.c_str(), "--udp-local", "127.0.0.1:0",
            "--udp-remote", "127.0.0.1:9", "--shell-port", "-1", "--no-terminal",
            static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  int files = 0;
  long records = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.size() < 4 || name.substr(name.size() - 4) != ".csv") continue;
    ++files;
    std::ifstream in(e.path());
    std::string header, line;
    std::getline(in, header);
    const auto columns = std::count(header.begin(), header.end(), ',');
    EXPECT_GT(columns, 3) << name;
    while (std::getline(in, line)) {
      // A record cut by the kill would have fewer fields (or no newline, which
      // getline also reports as a shorter last line).
      EXPECT_EQ(std::count(line.begin(), line.end(), ','), columns) << name << ": " << line;
      ++records;
    }
    std::ifstream raw(e.path(), std::ios::binary | std::ios::ate);
    const auto size = static_cast<std::streamoff>(raw.tellg());
    raw.seekg(size - 1);
    EXPECT_EQ(raw.get(), '\n') << name << " ends inside a record";
  }
  EXPECT_EQ(files, 2);
  EXPECT_GT(records, 100) << "about 1.4 s at 100 Hz of sensor and actuation records";
}

TEST(FirmwareShutdown, SigtermStopsAllThreadsCleanly) {
  const std::string dir = testing::TempDir("sigterm");
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string bin = std::string(UGV_BIN_DIR) + "/ugv-firmware";
    ::execl(bin.c_str(), bin.c_str(), "--storage", dir.c_str(), "--udp-local", "127.0.0.1:0",
            "--udp-remote", "127.0.0.1:9", "--shell-port", "0", "--no-terminal",
            static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  const auto t0 = std::chrono::steady_clock::now();
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
  const double stop_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_LT(stop_s, 1.0);
}

struct AppResult {
  int status = -1;
  std::string out, err;
};

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Runs ugv-firmware with `args` (a shell word list) to its end, stdout and stderr
/// apart. A firmware that starts instead of refusing is killed after 20 s (status 137).
AppResult RunFirmwareApp(const std::string& args) {
  const std::string dir = testing::TempDir("app_io");
  const std::string cmd = "timeout -s KILL 20 " + std::string(UGV_BIN_DIR) + "/ugv-firmware " +
                          args + " >" + dir + "/out 2>" + dir + "/err </dev/null";
  const int raw = std::system(cmd.c_str());
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, Slurp(dir + "/out"), Slurp(dir + "/err")};
}

int Lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

/// The contract of a bad option: exit 1, nothing on stdout, one stderr line
/// "ugv-firmware: error: ..." containing `expected`.
void ExpectOneLineError(const std::string& args, const std::string& expected) {
  const AppResult r = RunFirmwareApp(args);
  EXPECT_EQ(r.status, 1) << args << "\n" << r.err;
  EXPECT_EQ(Lines(r.err), 1) << args << "\n" << r.err;
  EXPECT_EQ(r.err.rfind("ugv-firmware: error: ", 0), 0u) << args << "\n" << r.err;
  EXPECT_NE(r.err.find(expected), std::string::npos) << args << "\n" << r.err;
  EXPECT_EQ(r.out, "") << args;
}

TEST(FirmwareApp, BadOptionsGiveOneLineErrorsAndExitOne) {
  const std::string dir = testing::TempDir("badopt");
  const std::string base = "--no-terminal --storage " + dir + " ";
  ExpectOneLineError(base + "--udp-local nonsense", "--udp-local: 'nonsense' is not HOST:PORT");
  { std::ofstream(dir + "/key.txt") << "abc\n"; }
  ExpectOneLineError(base + "--signing-key " + dir + "/key.txt", "64 hexadecimal");
  ExpectOneLineError(base + "--require-signing", "--require-signing needs --signing-key");
  // What the option parser itself rejects follows the same contract.
  ExpectOneLineError(base + "--bogus", "--bogus");
  ExpectOneLineError(base + "--udp-local", "--udp-local");
  ExpectOneLineError(base + "--shell-port 70000",
                     "--shell-port: 70000 is out of range (an integer from -1 to 65535)");
  ExpectOneLineError(base + "--shell-port=-2", "--shell-port: -2 is out of range");
  ExpectOneLineError(base + "--shell-port abc",
                     "--shell-port: 'abc' is not an integer from -1 to 65535");
  ExpectOneLineError(base + "--shell-port nan", "--shell-port: 'nan' is not an integer");
  // An unsigned option: "-1" must not wrap to the largest value.
  ExpectOneLineError(base + "--seed=-1",
                     "--seed: '-1' is not an integer from 0 to 18446744073709551615");
  ExpectOneLineError(base + "--seed nan", "--seed: 'nan' is not an integer");
  ExpectOneLineError(base + "--seed 1.5", "--seed: '1.5' is not an integer");
  ExpectOneLineError(base + "--seed 18446744073709551616",
                     "--seed: 18446744073709551616 is out of range");
  ExpectOneLineError(base + "--no-storage", "--storage excludes --no-storage");
}

TEST(FirmwareApp, LinkTimeoutMustBeAFiniteNumberInRange) {
  const std::string base =
      "--no-terminal --storage " + testing::TempDir("badtimeout") + " --link-timeout=";
  for (const char* v : {"nan", "NaN", "inf", "-inf", "1e400"}) {
    ExpectOneLineError(base + v, "--link-timeout: '" + std::string(v) + "' is not");
  }
  for (const char* v : {"0", "-1", "0.01", "61"}) {
    ExpectOneLineError(base + v,
                       "--link-timeout: " + std::string(v) + " is out of range (0.05 to 60 s)");
  }
  ExpectOneLineError(base + "abc", "--link-timeout: 'abc' is not a number");
  ExpectOneLineError("--no-terminal --link-timeout nan",
                     "--link-timeout: 'nan' is not a finite number");
}

TEST(FirmwareApp, StorageRootSystemAndEmptyPathsAreRefusedAtArgumentValidation) {
  ExpectOneLineError("--no-terminal --storage /proc/nope",
                     "--storage '/proc/nope': refused: inside the system directory /proc");
  ExpectOneLineError("--no-terminal --storage /",
                     "--storage '/': refused: the root directory cannot be the storage");
  ExpectOneLineError("--no-terminal --storage ''",
                     "--storage '': the storage directory must be a path, not empty");
  ExpectOneLineError("--no-terminal --storage /etc", "system directory /etc");
  ExpectOneLineError("--no-terminal --storage /usr/share/ugv", "system directory /usr");
  ExpectOneLineError("--no-terminal --storage /run/ugv", "system directory /run");
  EXPECT_FALSE(std::filesystem::exists("/proc/nope"));
}

TEST(FirmwareApp, VersionAndHelpExitZero) {
  const AppResult v = RunFirmwareApp("--version");
  EXPECT_EQ(v.status, 0);
  EXPECT_EQ(v.out, std::string("ugv-firmware ") + UGV_VERSION + "\n");
  EXPECT_EQ(v.err, "");
  const AppResult h = RunFirmwareApp("--help");
  EXPECT_EQ(h.status, 0);
  EXPECT_NE(h.out.find("--no-storage"), std::string::npos) << h.out;
  EXPECT_NE(h.out.find("--version"), std::string::npos) << h.out;
  EXPECT_EQ(h.err, "");
}

/// Starts ugv-firmware with `args`, waits until its stderr holds `marker`, stops it
/// with SIGTERM; returns its stderr and exit status.
AppResult RunFirmwareUntil(const std::vector<std::string>& args, const std::string& marker,
                           double timeout_s = 10.0) {
  const std::string dir = testing::TempDir("app_until");
  const std::string err_path = dir + "/err";
  const pid_t pid = ::fork();
  if (pid == 0) {
    const std::string bin = std::string(UGV_BIN_DIR) + "/ugv-firmware";
    std::vector<char*> argv{const_cast<char*>(bin.c_str())};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const int fd = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, STDERR_FILENO);
    ::execv(bin.c_str(), argv.data());
    std::_Exit(127);
  }
  AppResult r;
  WaitUntil([&] { return Slurp(err_path).find(marker) != std::string::npos; }, timeout_s);
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = Slurp(err_path);
  return r;
}

TEST(FirmwareApp, BannerSaysShellOffAndNoStorage) {
  const AppResult r =
      RunFirmwareUntil({"--no-terminal", "--shell-port", "-1", "--no-storage", "--udp-local",
                        "127.0.0.1:0", "--udp-remote", "127.0.0.1:9"},
                       "ugv-firmware ready");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(
      r.err.find(", shell off, storage off (--no-storage): not logging, calibration not stored,"),
      std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find(":-1"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("ugv-firmware ready: SYS_SAFE, no storage: not logging"), std::string::npos)
      << r.err;
}

TEST(FirmwareApp, StorageThatIsARegularFileIsReportedAsAFailure) {
  const std::string file = testing::TempDir("app_storage_file") + "/file";
  std::ofstream(file) << "x";
  const AppResult r =
      RunFirmwareUntil({"--no-terminal", "--shell-port", "0", "--storage", file, "--udp-local",
                        "127.0.0.1:0", "--udp-remote", "127.0.0.1:9"},
                       "SYS_FAILSAFE_STORAGE");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("ugv-firmware: FAILSAFE: storage not mounted (path '" + file +
                       "' is not a directory): SYS_FAILSAFE_STORAGE, arming refused until a "
                       "restart mounts it\n"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("shell tcp 127.0.0.1:"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("ready"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace ugv::firmware
