// Key decoding of `ugv teleop`: terminal bytes -> key events -> stick.

#include <gtest/gtest.h>

#include "teleop_keys.h"

namespace {

using ugv::cli::teleop::ApplyKey;
using ugv::cli::teleop::Key;
using ugv::cli::teleop::KeyDecoder;
using ugv::cli::teleop::Stick;
using Keys = std::vector<Key>;

TEST(TeleopKeys, WasdAndSpaceAndQuitInBothCases) {
  KeyDecoder d;
  EXPECT_EQ(d.Feed("wasdWASD q.Q"),
            (Keys{Key::kUp, Key::kLeft, Key::kDown, Key::kRight, Key::kUp, Key::kLeft, Key::kDown,
                  Key::kRight, Key::kStop, Key::kQuit, Key::kPause, Key::kQuit}));
}

TEST(TeleopKeys, ArrowEscapeSequencesInNormalAndApplicationCursorMode) {
  KeyDecoder d;
  EXPECT_EQ(d.Feed("\x1b[A\x1b[B\x1b[C\x1b[D"),
            (Keys{Key::kUp, Key::kDown, Key::kRight, Key::kLeft}));
  EXPECT_EQ(d.Feed("\x1bOA\x1bOB\x1bOC\x1bOD"),
            (Keys{Key::kUp, Key::kDown, Key::kRight, Key::kLeft}));
}

TEST(TeleopKeys, ArrowWithModifierParametersIsStillAnArrow) {
  KeyDecoder d;
  EXPECT_EQ(d.Feed("\x1b[1;5A\x1b[1;2D"), (Keys{Key::kUp, Key::kLeft}));
}

TEST(TeleopKeys, SequenceSplitAcrossReadsIsDecodedOnce) {
  KeyDecoder d;
  EXPECT_TRUE(d.Feed("\x1b").empty());
  EXPECT_TRUE(d.pending());
  EXPECT_TRUE(d.Feed("[").empty());
  EXPECT_EQ(d.Feed("Cw"), (Keys{Key::kRight, Key::kUp}));
  EXPECT_FALSE(d.pending());
}

TEST(TeleopKeys, EscapeSequenceLettersAreNotWasdKeys) {
  // ESC [ D is "left", not 'D' (= right in WASD); ESC O A is "up", not 'A' (= left).
  KeyDecoder d;
  EXPECT_EQ(d.Feed("\x1b[D"), (Keys{Key::kLeft}));
  EXPECT_EQ(d.Feed("\x1bOA"), (Keys{Key::kUp}));
}

TEST(TeleopKeys, UnknownSequencesAndOtherBytesAreIgnored) {
  KeyDecoder d;
  // Home (ESC [ H), Delete (ESC [ 3 ~), F5 (ESC [ 1 5 ~), digits, newline, 'x'.
  EXPECT_EQ(d.Feed("\x1b[H\x1b[3~\x1b[15~19\nx\rw"), (Keys{Key::kUp}));
}

TEST(TeleopKeys, LoneEscapeFollowedByAKeyKeepsTheKey) {
  KeyDecoder d;
  EXPECT_EQ(d.Feed("\x1bq"), (Keys{Key::kQuit}));
  EXPECT_EQ(d.Feed("\x1b\x1b[A"), (Keys{Key::kUp}));
}

TEST(TeleopKeys, FlushDropsAPendingLoneEscape) {
  KeyDecoder d;
  EXPECT_TRUE(d.Feed("\x1b").empty());
  d.Flush();
  EXPECT_FALSE(d.pending());
  // No longer a sequence: '[' is ignored and 'A' is the WASD key "left".
  EXPECT_EQ(d.Feed("[A"), (Keys{Key::kLeft}));
}

TEST(TeleopKeys, OverlongSequenceIsAbandoned) {
  KeyDecoder d;
  // 20 parameter bytes: the decoder gives up and later keys count again.
  EXPECT_EQ(d.Feed("\x1b[11111111111111111111w"), (Keys{Key::kUp}));
}

TEST(TeleopKeys, ControlCAndControlDQuit) {
  KeyDecoder d;
  EXPECT_EQ(d.Feed("\x03\x04"), (Keys{Key::kQuit, Key::kQuit}));
}

TEST(TeleopStick, KeysStepThrottleAndSteer) {
  Stick s;
  s = ApplyKey(s, Key::kUp, 200);
  s = ApplyKey(s, Key::kUp, 200);
  s = ApplyKey(s, Key::kRight, 200);
  EXPECT_EQ(s, (Stick{400, 200}));
  s = ApplyKey(s, Key::kDown, 200);
  s = ApplyKey(s, Key::kLeft, 200);
  s = ApplyKey(s, Key::kLeft, 200);
  EXPECT_EQ(s, (Stick{200, -200}));
}

TEST(TeleopStick, SpaceZeroesTheStick) {
  EXPECT_EQ(ApplyKey(Stick{600, -400}, Key::kStop, 200), Stick{});
}

TEST(TeleopStick, ClampsToFullStick) {
  Stick s;
  for (int i = 0; i < 10; ++i) s = ApplyKey(ApplyKey(s, Key::kUp, 300), Key::kLeft, 300);
  EXPECT_EQ(s, (Stick{1000, -1000}));
}

TEST(TeleopStick, QuitAndPauseLeaveTheStick) {
  EXPECT_EQ(ApplyKey(Stick{400, 200}, Key::kQuit, 200), (Stick{400, 200}));
  EXPECT_EQ(ApplyKey(Stick{400, 200}, Key::kPause, 200), (Stick{400, 200}));
}

}  // namespace
