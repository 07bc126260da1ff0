#include "teleop_keys.h"

#include <unistd.h>

#include <algorithm>

namespace ugv::cli::teleop {

const char* ToString(Key k) {
  switch (k) {
    case Key::kUp:
      return "up";
    case Key::kDown:
      return "down";
    case Key::kLeft:
      return "left";
    case Key::kRight:
      return "right";
    case Key::kStop:
      return "stop";
    case Key::kQuit:
      return "quit";
    case Key::kPause:
      return "pause";
  }
  return "?";
}

std::optional<Key> KeyDecoder::Plain(char c) const {
  switch (c) {
    case 'w':
    case 'W':
      return Key::kUp;
    case 's':
    case 'S':
      return Key::kDown;
    case 'a':
    case 'A':
      return Key::kLeft;
    case 'd':
    case 'D':
      return Key::kRight;
    case ' ':
      return Key::kStop;
    case 'q':
    case 'Q':
    case 0x03:
    case 0x04:
      return Key::kQuit;
    case '.':
      return Key::kPause;
    default:
      return std::nullopt;
  }
}

std::vector<Key> KeyDecoder::Feed(std::string_view bytes) {
  // Longer CSI sequences than this are not keys we know; give up on them so a
  // stream of garbage cannot keep the decoder swallowing real keys forever.
  constexpr int kMaxSequence = 8;
  std::vector<Key> keys;
  for (const char c : bytes) {
    switch (state_) {
      case State::kIdle:
        if (c == '\x1b') {
          state_ = State::kEscape;
        } else if (const auto k = Plain(c)) {
          keys.push_back(*k);
        }
        break;
      case State::kEscape:
        if (c == '[' || c == 'O') {
          state_ = State::kSequence;
          sequence_length_ = 0;
        } else if (c == '\x1b') {
          // ESC ESC: the first was a lone Escape key, the second may start a sequence.
        } else {
          // A lone ESC followed by an ordinary key (Alt+key in many terminals): the key counts.
          state_ = State::kIdle;
          if (const auto k = Plain(c)) keys.push_back(*k);
        }
        break;
      case State::kSequence: {
        const auto u = static_cast<unsigned char>(c);
        if (u >= 0x30 && u <= 0x3f) {  // parameter bytes ("1;5")
          if (++sequence_length_ > kMaxSequence) state_ = State::kIdle;
          break;
        }
        state_ = State::kIdle;
        if (u >= 0x40 && u <= 0x7e) {  // final byte
          if (c == 'A')
            keys.push_back(Key::kUp);
          else if (c == 'B')
            keys.push_back(Key::kDown);
          else if (c == 'C')
            keys.push_back(Key::kRight);
          else if (c == 'D')
            keys.push_back(Key::kLeft);
          // other final bytes: Home, End, F-keys, ...: not ours
        } else if (c == '\x1b') {
          state_ = State::kEscape;  // a broken sequence followed by a new one
        }
        break;
      }
    }
  }
  return keys;
}

Stick ApplyKey(Stick s, Key k, int step) {
  step = std::clamp(step, 1, kStickMax);
  switch (k) {
    case Key::kUp:
      s.throttle += step;
      break;
    case Key::kDown:
      s.throttle -= step;
      break;
    case Key::kLeft:
      s.steer -= step;
      break;
    case Key::kRight:
      s.steer += step;
      break;
    case Key::kStop:
      s = Stick{};
      break;
    case Key::kQuit:
    case Key::kPause:
      break;
  }
  s.throttle = std::clamp(s.throttle, -kStickMax, kStickMax);
  s.steer = std::clamp(s.steer, -kStickMax, kStickMax);
  return s;
}

RawTerminal::RawTerminal(int fd) : fd_(fd) {
  if (!::isatty(fd_) || ::tcgetattr(fd_, &saved_) != 0) return;
  termios raw = saved_;
  raw.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO);  // byte by byte, no echo; ISIG stays
  raw.c_iflag &= ~static_cast<tcflag_t>(IXON | ICRNL);  // Ctrl-S/Ctrl-Q are bytes, not flow control
  raw.c_cc[VMIN] = 0;                                   // reads never block (poll decides)
  raw.c_cc[VTIME] = 0;
  active_ = ::tcsetattr(fd_, TCSANOW, &raw) == 0;
}

RawTerminal::~RawTerminal() { Restore(); }

void RawTerminal::Restore() {
  if (!active_) return;
  ::tcsetattr(fd_, TCSANOW, &saved_);
  active_ = false;
}

}  // namespace ugv::cli::teleop
