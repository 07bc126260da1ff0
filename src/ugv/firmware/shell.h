#pragma once
// The firmware's command line (docs/firmware.md, thesis §3.3.3), identical on the
// terminal and on the loopback TCP port: top info thread clear help display
// display_r arm calibration ls cat reset auto manual, plus disarm and safe.
// `top` and `display_r` repeat until a key is pressed. `ls` and `cat` see only
// the storage's files: a symbolic link leading out of it is refused.

#include <atomic>
#include <string>
#include <string_view>

#include "ugv/firmware/hal.h"

namespace ugv::firmware {

class Firmware;

class Shell {
 public:
  explicit Shell(Firmware& fw) : fw_(fw) {}
  /// Prompts and executes lines until the input closes or `stop` is set.
  void RunSession(ShellIo& io, const std::atomic<bool>& stop);
  /// Executes one command line, writing its output to io.
  void Execute(std::string_view line, ShellIo& io, const std::atomic<bool>& stop);
  static std::string Help();

 private:
  std::string Display() const;
  std::string Top() const;
  std::string StorageStatus() const;
  /// The `info` report: memory, uptime, scheduling, jitter, link, logger, calibration.
  std::string Info() const;
  Firmware& fw_;
};

}  // namespace ugv::firmware
