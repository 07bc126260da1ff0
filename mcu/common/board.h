#pragma once
// What a board file (mcu/mps2/, mcu/k64f/) provides to the common runtime.

#include <cstddef>
#include <cstdint>

namespace ugv::mcu {

/// The core clock [Hz] that SysTick counts (CLKSOURCE = processor clock).
std::uint32_t BoardCoreClockHz();
/// Clocks, pins and the UARTs; called first by main.
void BoardInit();
/// The console (text: boot banner, STATUSTEXT echo, reports); blocking.
void BoardConsoleWrite(const char* text, std::size_t len);
/// Ends the program (QEMU: semihosting exit with the code; a board: reset).
[[noreturn]] void BoardExit(int code);
/// A one-line description for the shell's `info`.
const char* BoardDescription();

}  // namespace ugv::mcu
