// The storage as a failure (a storage that cannot be mounted refuses arming,
// --no-storage runs without one), the storage paths refused, the symbolic-link
// policy of the shell's file commands, the shell server's session limit and the
// reclaiming of finished sessions, and long STATUSTEXTs sent in chunks.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <filesystem>
#include <fstream>
#include <memory>

#include "rig.h"

namespace ugv::firmware {
namespace {

namespace fs = std::filesystem;
namespace mav = ugv::mavlink;
using testing::Command;
using testing::Rig;
using testing::WaitUntil;

constexpr const char* kPrompt = "ugv@firmware >> ";

/// A TCP shell client: reads until a marker appears, with a deadline.
class ShellClient {
 public:
  explicit ShellClient(int port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0;
  }
  ~ShellClient() { Close(); }
  ShellClient(const ShellClient&) = delete;
  ShellClient& operator=(const ShellClient&) = delete;
  bool connected() const { return connected_; }
  void Send(const std::string& text) { ::send(fd_, text.data(), text.size(), MSG_NOSIGNAL); }
  /// Reads until `marker` appears after what earlier calls consumed; false on
  /// the deadline or when the server closes first.
  bool WaitFor(const std::string& marker, double timeout_s = 5.0) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    for (;;) {
      const std::size_t at = out_.find(marker, consumed_);
      if (at != std::string::npos) {
        consumed_ = at + marker.size();
        return true;
      }
      if (closed_ || std::chrono::steady_clock::now() >= end) return false;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      char buf[4096];
      const ssize_t n = ::recv(fd_, buf, sizeof(buf), 0);
      if (n <= 0) {
        closed_ = true;
        continue;
      }
      out_.append(buf, static_cast<std::size_t>(n));
    }
  }
  /// Waits until the server closes the connection.
  bool WaitClosed(double timeout_s = 5.0) {
    WaitFor("\x01never\x01", timeout_s);
    return closed_;
  }
  /// Runs one command: waits for its output marker and the next prompt.
  bool Run(const std::string& command, const std::string& marker) {
    Send(command + "\n");
    return WaitFor(marker) && WaitFor(kPrompt);
  }
  void Close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  const std::string& output() const { return out_; }

 private:
  int fd_ = -1;
  bool connected_ = false;
  bool closed_ = false;
  std::string out_;
  std::size_t consumed_ = 0;
};

/// Receives until `pred(whole text)` holds for a reassembled STATUSTEXT or the ACK of
/// `ack_command` (when not 0) arrived and pred held; returns the ACK result (-1 none).
int WaitTextAndAck(testing::Peer& peer, std::uint16_t ack_command,
                   const std::function<bool(const std::string&)>& pred,
                   std::vector<std::string>* texts, double timeout_s = 3.0) {
  mav::StatustextAssembler assembler;
  int ack = -1;
  bool seen = false;
  // Peer::WaitFor hides the frame header: every STATUSTEXT here comes from the firmware (1, 1).
  peer.WaitFor(
      [&](const mav::Message& m) {
        if (const auto* a = std::get_if<mav::CommandAck>(&m); a && a->command == ack_command)
          ack = a->result;
        if (const auto* s = std::get_if<mav::Statustext>(&m)) {
          for (auto& t : assembler.Add(1, 1, *s)) {
            if (pred(t.text)) seen = true;
            texts->push_back(t.text);
          }
        }
        return seen && (ack_command == 0 || ack >= 0);
      },
      timeout_s);
  return ack;
}

std::string Joined(const std::vector<std::string>& texts) {
  std::string all;
  for (const auto& t : texts) all += t + "\n";
  return all;
}

// --- Storage failure at start. ---

TEST(FirmwareStorage, StorageThatIsARegularFileIsAFailureStateThatRefusesArming) {
  const std::string parent = testing::TempDir("storage_file");
  const std::string file = parent + "/not_a_directory";
  std::ofstream(file) << "a regular file\n";
  Rig rig("storage_file", {}, /*calibrated=*/true, testing::Peer::DefaultConfig(), file);
  ASSERT_TRUE(WaitUntil([&] { return rig.fw().state() == FsmState::kFailsafeStorage; }, 3.0))
      << ToString(rig.fw().state());
  EXPECT_TRUE(rig.fw().flags().storage_failed);
  EXPECT_FALSE(rig.fw().flags().storage_mounted);
  EXPECT_FALSE(rig.fw().flags().logger_running) << "no logging on a storage that is not there";
  const std::string reason = "storage not mounted (path '" + file + "' is not a directory)";
  EXPECT_EQ(rig.fw().storage_problem(), reason);

  // Arming over MAVLink: COMMAND_ACK DENIED and the whole reason as STATUSTEXT (chunked:
  // it is longer than 50 characters).
  rig.peer().Send(Command(mav::kCmdComponentArmDisarm, 1));
  std::vector<std::string> texts;
  const int ack = WaitTextAndAck(
      rig.peer(), mav::kCmdComponentArmDisarm,
      [](const std::string& t) { return t.rfind("arming refused", 0) == 0; }, &texts);
  EXPECT_EQ(ack, mav::kResultDenied);
  const std::string all = Joined(texts);
  EXPECT_NE(all.find("arming refused: " + reason + "\n"), std::string::npos) << all;
  EXPECT_NE(all.find("FAILSAFE: " + reason), std::string::npos) << "reported at start\n" << all;
  EXPECT_FALSE(rig.fw().flags().armed);
  EXPECT_FALSE(rig.fw().Arm().ok);
  EXPECT_EQ(rig.fw().Arm().reason, reason);

  // The ground sees the failure state.
  mav::Heartbeat hb;
  EXPECT_TRUE(rig.peer().WaitFor(
      [&](const mav::Message& m) {
        const auto* h = std::get_if<mav::Heartbeat>(&m);
        if (h) hb = *h;
        return h != nullptr;
      },
      2.0));
  EXPECT_EQ(hb.custom_mode, static_cast<std::uint32_t>(FsmState::kFailsafeStorage));
  EXPECT_EQ(hb.system_status, mav::kMavStateCritical);
  EXPECT_EQ(hb.base_mode & mav::kModeFlagSafetyArmed, 0);

  // Nor can a mode be selected; the shell says why arming is refused.
  Reason why;
  EXPECT_FALSE(rig.fw().Request(FsmEvent::kSelectAuto, &why));
  ShellClient shell(rig.hal().shell_server()->port());
  ASSERT_TRUE(shell.WaitFor(kPrompt));
  EXPECT_TRUE(shell.Run("arm", "arming refused: " + reason)) << shell.output();
  EXPECT_TRUE(shell.Run("ls", "ls: " + reason)) << shell.output();
  rig.Stop();
  EXPECT_TRUE(fs::is_regular_file(file)) << "the file is left alone";
}

TEST(FirmwareStorage, StorageThatCannotBeCreatedIsAFailureState) {
  const std::string missing = testing::TempDir("storage_missing") + "/no/such/parent";
  Rig rig("storage_missing", {}, true, testing::Peer::DefaultConfig(), missing);
  ASSERT_TRUE(WaitUntil([&] { return rig.fw().state() == FsmState::kFailsafeStorage; }, 3.0));
  EXPECT_NE(rig.fw().storage_problem().find("path '" + missing + "' cannot be created"),
            std::string::npos)
      << rig.fw().storage_problem();
  rig.peer().Send(Command(mav::kCmdComponentArmDisarm, 1));
  EXPECT_EQ(rig.peer().WaitAck(mav::kCmdComponentArmDisarm), mav::kResultDenied);
  EXPECT_FALSE(rig.fw().flags().armed);
}

TEST(FirmwareStorage, NoStorageRunsWithoutLoggingAndKeepsTheCalibrationInMemory) {
  FirmwareOptions fo;
  fo.storage_enabled = false;
  Rig rig("no_storage", fo, /*calibrated=*/false);
  ASSERT_TRUE(WaitUntil([&] { return rig.fw().state() == FsmState::kSafe; }, 3.0));
  EXPECT_FALSE(rig.fw().flags().storage_failed);
  EXPECT_FALSE(rig.fw().flags().logger_running);
  EXPECT_EQ(rig.fw().Arm().reason, "magnetometer not calibrated") << "not a storage refusal";
  rig.peer().Send(Command(mav::kCmdPreflightCalibration, 0, 1));
  ASSERT_EQ(rig.peer().WaitAck(mav::kCmdPreflightCalibration), mav::kResultAccepted);
  ASSERT_TRUE(WaitUntil(
      [&] {
        return rig.fw().state() == FsmState::kSafe && rig.fw().flags().magnetometer_calibrated;
      },
      30.0))
      << rig.fw().last_calibration_message();
  EXPECT_NE(rig.fw().last_calibration_message().find("kept in memory"), std::string::npos)
      << rig.fw().last_calibration_message();
  EXPECT_TRUE(rig.fw().Arm().ok);
  ShellClient shell(rig.hal().shell_server()->port());
  ASSERT_TRUE(shell.WaitFor(kPrompt));
  EXPECT_TRUE(shell.Run("cat mag_calibration.json", "cat: storage off")) << shell.output();
  rig.Stop();
  EXPECT_TRUE(fs::is_empty(rig.dir())) << "nothing was written: no log, no calibration file";
}

TEST(FirmwareStorage, RootEmptyAndSystemDirectoriesAreRefused) {
  using host::StorageDirProblem;
  for (const char* dir :
       {"/", "//", "/proc", "/proc/nope", "/sys/x", "/dev", "/etc/", "/etc/ugv", "/usr/lib/ugv",
        "/bin", "/sbin/x", "/lib/x", "/boot", "/run/ugv", "/tmp/../etc/ugv", "/./proc/./x"}) {
    const std::string why = StorageDirProblem(dir);
    EXPECT_EQ(why.rfind("refused: ", 0), 0u) << dir << ": " << why;
  }
  EXPECT_NE(StorageDirProblem("/").find("root directory"), std::string::npos);
  EXPECT_NE(StorageDirProblem("/proc/nope").find("system directory /proc"), std::string::npos);
  EXPECT_NE(StorageDirProblem("").find("not empty"), std::string::npos);
  const std::string tmp = testing::TempDir("storage_paths");
  for (const std::string& dir : {tmp, tmp + "/new", std::string("/procedures_ugv_x"),
                                 std::string("/var/tmp/ugv_x"), std::string("relative_storage")}) {
    EXPECT_EQ(StorageDirProblem(dir), "") << dir;
  }
  // A symbolic link into a system directory is resolved.
  fs::create_symlink("/etc", tmp + "/etc_link");
  const std::string why = StorageDirProblem(tmp + "/etc_link/ugv");
  EXPECT_NE(why.find("resolves to '/etc/ugv'"), std::string::npos) << why;
  // Mounting refuses them too, naming the path, and writes nothing.
  host::DirectoryStorage proc("/proc/nope");
  std::string reason;
  EXPECT_FALSE(proc.Mount(&reason));
  EXPECT_EQ(reason.rfind("path '/proc/nope': refused", 0), 0u) << reason;
}

// --- Symbolic links in the storage. ---

TEST(FirmwareShell, FileCommandsRefuseSymlinksLeadingOutOfTheStorage) {
  Rig rig("symlinks");
  const std::string outside =
      (fs::path(rig.dir()).parent_path() / ("ugv_fw_outside_" + std::to_string(::getpid())))
          .string();
  std::ofstream(outside) << "OUTSIDE-SECRET\n";
  fs::create_symlink("/etc/hostname", rig.dir() + "/link.csv");
  fs::create_symlink("../" + fs::path(outside).filename().string(), rig.dir() + "/relative.csv");
  fs::create_symlink(rig.dir() + "/mag_calibration.json", rig.dir() + "/inside.json");
  std::string hostname;
  std::ifstream("/etc/hostname") >> hostname;

  ShellClient shell(rig.hal().shell_server()->port());
  ASSERT_TRUE(shell.WaitFor(kPrompt));
  EXPECT_TRUE(shell.Run("cat link.csv", "cat: link.csv: refused: ")) << shell.output();
  EXPECT_TRUE(
      shell.Run("cat relative.csv",
                "cat: relative.csv: refused: a symbolic link leading out of the storage directory"))
      << shell.output();
  EXPECT_TRUE(shell.Run("cat inside.json", "\"hard_iron_ut\""))
      << "a link inside the storage is fine";
  EXPECT_TRUE(shell.Run("ls", "inside.json")) << shell.output();
  EXPECT_EQ(shell.output().find("OUTSIDE-SECRET"), std::string::npos) << shell.output();
  if (!hostname.empty()) {
    EXPECT_EQ(shell.output().find(hostname), std::string::npos) << shell.output();
  }
  for (const FileInfo& f : rig.hal().storage().List()) {
    EXPECT_NE(f.name, "link.csv");
    EXPECT_NE(f.name, "relative.csv");
  }
  // Never appended through a link either (the logger's way of writing).
  EXPECT_LT(rig.hal().storage().CreateNew("relative.csv"), 0);
  std::string content;
  std::ifstream in(outside);
  std::getline(in, content);
  EXPECT_EQ(content, "OUTSIDE-SECRET");
  fs::remove(outside);
}

// --- Shell sessions. ---

TEST(FirmwareShell, HundredSequentialSessionsAllWork) {
  Rig rig("shell_seq");
  const int port = rig.hal().shell_server()->port();
  for (int i = 0; i < 100; ++i) {
    ShellClient c(port);
    ASSERT_TRUE(c.connected()) << "session " << i + 1;
    ASSERT_TRUE(c.WaitFor(kPrompt)) << "session " << i + 1 << ": " << c.output();
    ASSERT_TRUE(c.Run("display", "state SYS_SAFE")) << "session " << i + 1 << ": " << c.output();
  }
  EXPECT_TRUE(WaitUntil([&] { return rig.fw().shell_sessions() == 0; }, 3.0))
      << rig.fw().shell_sessions();
}

TEST(FirmwareShell, EightConcurrentSessionsANinthIsRefusedAndClosedOnesAreReclaimed) {
  Rig rig("shell_conc");
  const int port = rig.hal().shell_server()->port();
  for (int round = 0; round < 2; ++round) {
    std::vector<std::unique_ptr<ShellClient>> open;
    for (int i = 0; i < kMaxShellSessions; ++i) {
      open.push_back(std::make_unique<ShellClient>(port));
      ASSERT_TRUE(open.back()->WaitFor(kPrompt)) << "round " << round << " session " << i + 1;
    }
    for (auto& c : open) ASSERT_TRUE(c->Run("display", "state SYS_SAFE")) << c->output();
    EXPECT_EQ(rig.fw().shell_sessions(), kMaxShellSessions);
    ShellClient ninth(port);
    EXPECT_TRUE(
        ninth.WaitFor("too many shell sessions: 8 are open, the limit; close one and retry"))
        << ninth.output();
    EXPECT_TRUE(ninth.WaitClosed()) << "the refused connection is closed";
    EXPECT_TRUE(open[0]->Run("info", "shell sessions: 8 open (limit 8)")) << open[0]->output();
    open.clear();  // all close
    ASSERT_TRUE(WaitUntil([&] { return rig.fw().shell_sessions() == 0; }, 3.0))
        << rig.fw().shell_sessions();
    ShellClient again(port);
    ASSERT_TRUE(again.WaitFor(kPrompt)) << again.output();
    EXPECT_TRUE(again.Run("display", "state SYS_SAFE"));
    again.Close();
    ASSERT_TRUE(WaitUntil([&] { return rig.fw().shell_sessions() == 0; }, 3.0));
  }
}

TEST(FirmwareShell, SessionClosedDuringACalibrationIsReclaimedAtOnce) {
  FirmwareOptions fo;
  fo.calibration_turn_rad = 1e6;  // the calibration outlasts the test (it times out after 30 s)
  fo.calibration_timeout_s = 30.0;
  Rig rig("shell_cal", fo);
  {
    ShellClient c(rig.hal().shell_server()->port());
    ASSERT_TRUE(c.WaitFor(kPrompt));
    c.Send("calibration\n");
    ASSERT_TRUE(c.WaitFor("rotating in place")) << c.output();
    EXPECT_EQ(rig.fw().shell_sessions(), 1);
  }
  EXPECT_TRUE(WaitUntil([&] { return rig.fw().shell_sessions() == 0; }, 2.0))
      << rig.fw().shell_sessions();
  EXPECT_EQ(rig.fw().state(), FsmState::kCalibrating)
      << "the calibration goes on without the terminal";
}

// --- Long status texts. ---

TEST(FirmwareTelemetry, LongStatustextArrivesWholeInChunks) {
  Rig rig("long_text");
  std::string text = "a long report:";
  for (int i = 0; text.size() < 180; ++i) text += " part " + std::to_string(i);
  // Collect the raw chunks and reassemble.
  std::vector<mav::Statustext> chunks;
  mav::StatustextAssembler assembler;
  std::string whole;
  rig.fw().Status(mav::kSeverityNotice, text);
  EXPECT_TRUE(rig.peer().WaitFor(
      [&](const mav::Message& m) {
        if (const auto* s = std::get_if<mav::Statustext>(&m); s && s->id != 0) {
          chunks.push_back(*s);
          for (auto& t : assembler.Add(1, 1, *s)) whole = t.text;
        }
        return !whole.empty();
      },
      3.0));
  EXPECT_EQ(whole, text);
  ASSERT_EQ(chunks.size(), text.size() / 50 + 1);
  for (std::size_t i = 0; i < chunks.size(); ++i) {
    EXPECT_EQ(chunks[i].chunk_seq, i);
    EXPECT_EQ(chunks[i].id, chunks[0].id);
    EXPECT_EQ(chunks[i].severity, mav::kSeverityNotice);
  }
}

}  // namespace
}  // namespace ugv::firmware
