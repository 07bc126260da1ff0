// The lockstep image (docs/firmware.md, "Lockstep check"): the firmware core
// compiled for Cortex-M4F replays a recorded stream (src/ugv/firmware/lockstep.h)
// and prints what it did, for comparison with the host build's replay of the same
// file. The stream is read from the host through semihosting; its path is the
// second word of the semihosting command line:
//   qemu-system-arm -M mps2-an386 -kernel ugv_lockstep_mps2.elf -nographic -monitor none
//     -semihosting-config enable=on,target=native,arg=lockstep,arg=STREAM
// Exit status 0 when the stream was replayed, 1 when it could not be read or is
// malformed (the reason on the console).

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <span>

#include "../common/board.h"
#include "../common/runtime.h"
#include "board_mps2.h"
#include "ugv/firmware/lockstep.h"

namespace {

using namespace ugv;

// Semihosting operations (ARM IHI 0098 §6).
constexpr int kSysOpen = 0x01, kSysClose = 0x02, kSysRead = 0x06, kSysFlen = 0x0C,
              kSysGetCmdline = 0x15;
constexpr int kOpenReadBinary = 1;  // "rb"
constexpr long kMaxStream = 2L * 1024 * 1024;

[[noreturn]] void Fail(const char* what, const char* detail) {
  std::printf("ugv-lockstep (mps2-an386): %s%s\n", what, detail);
  std::fflush(stdout);
  mcu::BoardExit(1);
}

void Write(void*, const char* text, std::size_t len) { mcu::BoardConsoleWrite(text, len); }
void Started(void*) { mcu::MarkStartupDone(); }
std::uint64_t Allocations(void*) { return mcu::Heap().allocations; }

}  // namespace

int main() {
  static char cmdline[512];
  struct {
    char* buffer;
    int length;
  } cmd{cmdline, sizeof cmdline - 1};
  if (mcu::mps2::Semihost(kSysGetCmdline, &cmd) != 0) Fail("no semihosting command line", "");
  cmdline[cmd.length] = '\0';
  const char* path = std::strchr(cmdline, ' ');
  if (path == nullptr || path[1] == '\0')
    Fail("usage: -semihosting-config ...,arg=lockstep,arg=STREAM; got: ", cmdline);
  ++path;

  struct {
    const char* name;
    int mode;
    int length;
  } open{path, kOpenReadBinary, static_cast<int>(std::strlen(path))};
  const int handle = mcu::mps2::Semihost(kSysOpen, &open);
  if (handle < 0) Fail("cannot open the stream ", path);
  const int size = mcu::mps2::Semihost(kSysFlen, &handle);
  if (size <= 0 || size > kMaxStream) Fail("stream empty or above 2 MiB: ", path);
  auto* bytes = static_cast<std::uint8_t*>(std::malloc(static_cast<std::size_t>(size)));
  if (bytes == nullptr) Fail("no memory for the stream ", path);
  struct {
    int handle;
    void* buffer;
    int length;
  } read{handle, bytes, size};
  if (mcu::mps2::Semihost(kSysRead, &read) != 0) Fail("cannot read the whole stream ", path);
  mcu::mps2::Semihost(kSysClose, &handle);

  firmware::LockstepHooks hooks;
  hooks.started = &Started;
  hooks.allocations = &Allocations;
  const firmware::LockstepResult r =
      firmware::RunLockstep(std::span<const std::uint8_t>(bytes, static_cast<std::size_t>(size)),
                            &Write, nullptr, &hooks);
  if (!r.ok) {
    std::printf("ugv-lockstep (mps2-an386): %s: %.*s at byte %u\n", path,
                static_cast<int>(r.error.size()), r.error.data(),
                static_cast<unsigned>(r.error_offset));
    std::fflush(stdout);
    mcu::BoardExit(1);
  }
  mcu::BoardExit(0);
}
