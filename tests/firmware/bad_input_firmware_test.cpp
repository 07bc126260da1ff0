// Bad input and faults reaching the firmware itself: an overlong shell line, an
// implausible magnetometer calibration (in the file and from a calibration run),
// a storage another firmware holds, and log files another writer made.

#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "rig.h"
#include "ugv/firmware/calibration_file.h"
#include "ugv/firmware/logger.h"
#include "ugv/firmware/mag_calibrator.h"
#include "ugv/firmware/ram_storage.h"
#include "ugv/navigation/mag_calibration.h"

namespace ugv::firmware {
namespace {

namespace fs = std::filesystem;
using testing::Rig;
using testing::WaitUntil;

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::size_t Count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// --- The shell: a line longer than kMaxShellLineBytes. ---

/// A terminal on a socket pair: the test writes to `keys`, the shell reads `io`.
struct Terminal {
  Terminal() {
    int fds[2];
    EXPECT_EQ(::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds), 0);
    keys = fds[0];
    io = std::make_unique<host::FdShellIo>(fds[1], fds[1], /*owns=*/true);
  }
  ~Terminal() { ::close(keys); }
  void Type(const std::string& text) const {
    ASSERT_EQ(::send(keys, text.data(), text.size(), MSG_NOSIGNAL),
              static_cast<ssize_t>(text.size()));
  }
  int keys = -1;
  std::unique_ptr<host::FdShellIo> io;
};

TEST(BadInputShell, AnOverlongLineIsDroppedUpToItsNewlineAndReportedOnce) {
  Terminal t;
  t.Type(std::string(kMaxShellLineBytes + 1, 'x') + "arm\nhelp\n");
  std::string line = "unchanged";
  EXPECT_EQ(t.io->ReadLine(&line, 1000), ShellIo::ReadStatus::kTooLong);
  EXPECT_EQ(line, "unchanged") << "none of its bytes reach a command";
  EXPECT_EQ(t.io->ReadLine(&line, 1000), ShellIo::ReadStatus::kLine);
  EXPECT_EQ(line, "help") << "the next full line is read normally";
  EXPECT_EQ(t.io->ReadLine(&line, 20), ShellIo::ReadStatus::kTimeout);
}

TEST(BadInputShell, AnOverlongLineArrivingInPiecesIsStillOneLine) {
  Terminal t;
  std::string line;
  t.Type(std::string(3000, 'y'));
  EXPECT_EQ(t.io->ReadLine(&line, 20), ShellIo::ReadStatus::kTimeout);
  t.Type(std::string(3000, 'y'));  // past the limit, still no newline
  EXPECT_EQ(t.io->ReadLine(&line, 20), ShellIo::ReadStatus::kTimeout);
  t.Type("arm");
  EXPECT_EQ(t.io->ReadLine(&line, 20), ShellIo::ReadStatus::kTimeout) << "no newline yet";
  t.Type("\ndisplay\n");
  EXPECT_EQ(t.io->ReadLine(&line, 1000), ShellIo::ReadStatus::kTooLong);
  EXPECT_EQ(t.io->ReadLine(&line, 1000), ShellIo::ReadStatus::kLine);
  EXPECT_EQ(line, "display");
}

TEST(BadInputShell, ALineOfExactlyTheLimitIsACommandLine) {
  Terminal t;
  t.Type(std::string(kMaxShellLineBytes, 'z') + "\n");
  std::string line;
  EXPECT_EQ(t.io->ReadLine(&line, 1000), ShellIo::ReadStatus::kLine);
  EXPECT_EQ(line.size(), kMaxShellLineBytes);
}

/// Reads what the shell wrote until `marker` appears (after `from`) or 5 s pass.
bool ReadUntil(int fd, std::string& out, const std::string& marker, std::size_t from = 0) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (out.find(marker, from) == std::string::npos) {
    if (std::chrono::steady_clock::now() >= end) return false;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 20) <= 0) continue;
    char buf[4096];
    const ssize_t n = ::recv(fd, buf, sizeof(buf), 0);
    if (n <= 0) return false;
    out.append(buf, static_cast<std::size_t>(n));
  }
  return true;
}

TEST(BadInputShell, TheFirmwareShellRefusesTheOverlongLineAndRunsNothingOfIt) {
  Rig rig("bad_shell");
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(rig.hal().shell_server()->port()));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
  std::string out;
  ASSERT_TRUE(ReadUntil(fd, out, "ugv@firmware >> ")) << out;
  const std::string junk = std::string(kMaxShellLineBytes + 1, 'x') + "arm\n";
  ASSERT_EQ(::send(fd, junk.data(), junk.size(), MSG_NOSIGNAL), static_cast<ssize_t>(junk.size()));
  ASSERT_TRUE(ReadUntil(fd, out, "line too long (max 4096 bytes)")) << out;
  const std::string help = "help\n";
  ::send(fd, help.data(), help.size(), MSG_NOSIGNAL);
  ASSERT_TRUE(ReadUntil(fd, out, "########################\n")) << out;
  ::close(fd);
  EXPECT_EQ(Count(out, "line too long"), 1u) << "one reply for the line";
  EXPECT_EQ(out.find("armed"), std::string::npos) << out;
  EXPECT_EQ(out.find("arming refused"), std::string::npos) << out;
  EXPECT_EQ(out.find("unknown command"), std::string::npos) << out;
  EXPECT_NE(out.find("##### COMMAND LIST #####"), std::string::npos) << out;
  EXPECT_FALSE(rig.fw().flags().armed);
}

// --- Magnetometer calibrations that cannot be right. ---

std::string CalibrationJson(const std::string& hard, const std::string& soft,
                            const std::string& field = "22.955") {
  return R"({"hard_iron_ut":)" + hard + R"(,"soft_iron_correction":)" + soft + R"(,"field_ut":)" +
         field + "}";
}
constexpr const char* kTwinSoft = "[0.911780,-0.070137,-0.070137,1.102152]";

std::string Refusal(const std::string& text) {
  std::string why;
  EXPECT_FALSE(CalibrationFromJson(text, &why)) << text;
  return why;
}

TEST(BadInputCalibration, TheTwinsCalibrationIsPlausible) {
  std::string why;
  EXPECT_TRUE(CalibrationFromJson(CalibrationJson("[11.0,-7.0]", kTwinSoft), &why)) << why;
}

TEST(BadInputCalibration, HardIronFarAboveTheEarthsFieldIsRefused) {
  EXPECT_EQ(Refusal(CalibrationJson("[1e300,-1e300]", kTwinSoft)),
            "mag_calibration.json: implausible calibration: field 'hard_iron_ut' (1e+300, "
            "-1e+300) uT is 1.414e+300 uT from zero, above 180 uT");
  EXPECT_EQ(Refusal(CalibrationJson("[500,-500]", kTwinSoft)),
            "mag_calibration.json: implausible calibration: field 'hard_iron_ut' (500, -500) uT "
            "is 707.1 uT from zero, above 180 uT");
  std::string why;
  EXPECT_TRUE(CalibrationFromJson(CalibrationJson("[120,-120]", kTwinSoft), &why))
      << "170 uT is within the bound: " << why;
}

TEST(BadInputCalibration, ASoftIronThatMirrorsOrDistortsTooMuchIsRefused) {
  EXPECT_EQ(Refusal(CalibrationJson("[11,-7]", "[0,1,1,0]")),
            "mag_calibration.json: implausible calibration: field 'soft_iron_correction' is not "
            "positive definite (determinant -1)");
  EXPECT_EQ(Refusal(CalibrationJson("[11,-7]", "[-1,0,0,-1]")),
            "mag_calibration.json: implausible calibration: field 'soft_iron_correction' is not "
            "positive definite (determinant 1)");
  EXPECT_EQ(Refusal(CalibrationJson("[11,-7]", "[1,0.2,0,1]")),
            "mag_calibration.json: implausible calibration: field 'soft_iron_correction' is not "
            "symmetric (0.2 vs 0)");
  EXPECT_EQ(Refusal(CalibrationJson("[11,-7]", "[4,0,0,0.25]")),
            "mag_calibration.json: implausible calibration: field 'soft_iron_correction' has "
            "condition number 16, above 3");
  EXPECT_EQ(Refusal(CalibrationJson("[11,-7]", "[2,0,0,2]")),
            "mag_calibration.json: implausible calibration: field 'soft_iron_correction' has "
            "determinant 4, not 1");
}

TEST(BadInputCalibration, AFieldRadiusThatIsNotTheEarthsIsRefused) {
  EXPECT_EQ(Refusal(CalibrationJson("[11,-7]", kTwinSoft, "500")),
            "mag_calibration.json: implausible calibration: field 'field_ut' 500 uT is outside "
            "5 .. 100 uT");
  EXPECT_EQ(Refusal(CalibrationJson("[11,-7]", kTwinSoft, "0.01")),
            "mag_calibration.json: implausible calibration: field 'field_ut' 0.01 uT is outside "
            "5 .. 100 uT");
}

TEST(BadInputCalibration, TheFirmwareStaysUncalibratedAndArmingSaysWhy) {
  const std::string dir = testing::TempDir("bad_cal");
  const std::string text = CalibrationJson("[500,-500]", kTwinSoft);
  std::ofstream(dir + "/" + kCalibrationFile) << text;
  Rig rig("bad_cal", {}, /*calibrated=*/false, testing::Peer::DefaultConfig(), dir);
  EXPECT_FALSE(rig.fw().flags().magnetometer_calibrated);
  ASSERT_TRUE(WaitUntil([&] { return rig.fw().sensors().seq > 2; }, 2.0));
  EXPECT_FALSE(rig.fw().sensors().mag_calibrated);
  EXPECT_TRUE(std::isnan(rig.fw().sensors().mag_heading_rad)) << "no heading from it";
  const ArmResult r = rig.fw().Arm();
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.reason,
            "magnetometer not calibrated (mag_calibration.json: implausible calibration: field "
            "'hard_iron_ut' (500, -500) uT is 707.1 uT from zero, above 180 uT)");
  EXPECT_FALSE(rig.fw().flags().armed);
  EXPECT_EQ(rig.fw().last_calibration_message(),
            "mag_calibration.json: implausible calibration: field 'hard_iron_ut' (500, -500) uT "
            "is 707.1 uT from zero, above 180 uT");
  rig.Stop();
  EXPECT_EQ(Slurp(dir + "/" + kCalibrationFile), text) << "the refused file is kept as it was";
}

constexpr std::int64_t kPeriodUs = 10'000;

TEST(BadInputCalibration, ACalibrationRunNeverStoresAnImplausibleFit) {
  // A clean turn around a hard iron of (500, -500) µT: an ellipse the fit finds exactly.
  RamStorage storage;
  MagCalibrator cal(7.0, 40.0);
  cal.SetUncalibrated("none yet");
  std::int64_t now = 0;
  cal.Begin(now);
  double psi = 0.0;
  for (int k = 0; cal.collecting() && k < 10'000; ++k) {
    SensorData s;
    s.mag.field_ut[0] = 500.0 + 20.0 * std::cos(psi);
    s.mag.field_ut[1] = -500.0 - 20.0 * std::sin(psi);
    s.mag_ok = true;
    s.imu.gyro_rad_s[2] = 2.0;
    now += kPeriodUs;
    psi += 0.02;
    cal.Collect(s, kPeriodUs, now);
  }
  ASSERT_TRUE(cal.fit_due());
  const CalibrationOutcome r = cal.Finish(&storage);
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(r.message.view().starts_with(
      "calibration failed: implausible fit: field 'hard_iron_ut' (500, -500) uT is 707.1 uT"))
      << r.message.view();
  EXPECT_FALSE(cal.calibrated());
  std::string text;
  EXPECT_FALSE(storage.ReadFile(kCalibrationFile, &text, nullptr)) << "nothing written: " << text;
}

// --- One firmware per storage; log files created new. ---

TEST(BadInputStorage, ASecondStorageObjectOnTheSameDirectoryDoesNotMount) {
  const std::string dir = testing::TempDir("lock");
  std::string why;
  {
    host::DirectoryStorage first(dir);
    ASSERT_TRUE(first.Mount(&why)) << why;
    EXPECT_TRUE(first.Mount(&why)) << "mounting again keeps the lock: " << why;
    host::DirectoryStorage second(dir);
    EXPECT_FALSE(second.Mount(&why));
    EXPECT_TRUE(second.in_use_elsewhere());
    EXPECT_EQ(why,
              fmt::format("storage '{}' is in use by another firmware (pid {})", dir, ::getpid()));
    for (const FileInfo& f : first.List()) EXPECT_NE(f.name, ".lock") << "the lock is not a file";
  }
  host::DirectoryStorage third(dir);
  EXPECT_TRUE(third.Mount(&why)) << "released with its holder: " << why;
  EXPECT_FALSE(third.in_use_elsewhere());
}

TEST(BadInputStorage, ALogFileAnotherWriterMadeIsNeverAppendedTo) {
  const std::string dir = testing::TempDir("excl");
  host::DirectoryStorage storage(dir);
  std::string why;
  ASSERT_TRUE(storage.Mount(&why)) << why;
  LoggerOptions o;
  o.max_file_bytes = 4096;
  StorageLogger logger(storage, o);
  LogRecord r;
  r.kind = LogRecord::Kind::kSensor;
  ASSERT_TRUE(logger.Write(std::span(&r, 1)));  // sensors_0001.csv
  // Another writer takes the next name meanwhile.
  const std::string foreign = "someone else's line\n";
  std::ofstream(dir + "/sensors_0002.csv") << foreign;
  for (int i = 0; i < 60; ++i) ASSERT_TRUE(logger.Write(std::span(&r, 1)));  // rotates
  EXPECT_EQ(Slurp(dir + "/sensors_0002.csv"), foreign) << "untouched";
  const std::string next = Slurp(dir + "/sensors_0003.csv");
  ASSERT_FALSE(next.empty()) << "the rotation skipped to the next free index";
  EXPECT_EQ(next.rfind(StorageLogger::SensorHeader(), 0), 0u);
  EXPECT_EQ(Count(next, "time_s,"), 1u) << "one header";
  EXPECT_EQ(storage.CreateNew("sensors_0003.csv"), Storage::kNameTaken);
}

}  // namespace
}  // namespace ugv::firmware
