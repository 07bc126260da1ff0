#pragma once
// Keyboard input of `ugv teleop`: terminal bytes -> key events -> stick.
//
// A terminal delivers bytes, not key presses and releases: an arrow key is the
// escape sequence ESC [ A..D (or ESC O A..D in the terminal's application
// cursor mode, and ESC [ 1 ; m A..D with a modifier), and there is no key-up
// event at all. So the stick is not "held": every press moves it one step and
// it stays there until another key moves it back or space zeroes it.
//
// KeyDecoder and ApplyKey are pure (no I/O) so they are unit-tested byte by
// byte; RawTerminal is the termios side (non-canonical, no echo), restored by
// its destructor.

#include <termios.h>

#include <optional>
#include <string_view>
#include <vector>

#include "ugv/teleop/stick.h"

namespace ugv::cli::teleop {

enum class Key {
  kUp,     ///< arrow up, w: throttle + step
  kDown,   ///< arrow down, s: throttle - step
  kLeft,   ///< arrow left, a: steer - step (to the left)
  kRight,  ///< arrow right, d: steer + step (to the right)
  kStop,   ///< space: throttle and steer 0
  kQuit,   ///< q, Q, Ctrl-C (0x03), Ctrl-D (0x04)
  kPause,  ///< '.': scripted input only, wait one control period (0.1 s)
};

const char* ToString(Key k);

/// Turns a byte stream (split anywhere) into key events. Bytes that are no key
/// (letters other than wasdq, digits, newlines, unknown escape sequences, a lone
/// ESC) produce nothing.
class KeyDecoder {
 public:
  std::vector<Key> Feed(std::string_view bytes);
  /// No more bytes for a while: a pending ESC was the Escape key itself (ignored).
  void Flush() { state_ = State::kIdle; }
  bool pending() const { return state_ != State::kIdle; }

 private:
  enum class State { kIdle, kEscape, kSequence };
  std::optional<Key> Plain(char c) const;
  State state_ = State::kIdle;
  int sequence_length_ = 0;  ///< bytes after "ESC [" so far (bounded)
};

using ::ugv::teleop::kStickMax;
using ::ugv::teleop::Stick;

/// The stick after one key (step in stick units, 1..1000, clamped to ±1000).
/// kQuit and kPause leave it unchanged (quitting zeroes it elsewhere).
Stick ApplyKey(Stick s, Key k, int step);

/// Puts a terminal file descriptor into non-canonical, no-echo mode (signals
/// stay on, so Ctrl-C still raises SIGINT) and restores the saved settings when
/// destroyed or on Restore(). Not a terminal: does nothing.
class RawTerminal {
 public:
  explicit RawTerminal(int fd);
  ~RawTerminal();
  RawTerminal(const RawTerminal&) = delete;
  RawTerminal& operator=(const RawTerminal&) = delete;
  void Restore();
  bool active() const { return active_; }

 private:
  int fd_;
  bool active_ = false;
  termios saved_{};
};

}  // namespace ugv::cli::teleop
