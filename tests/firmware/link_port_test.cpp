// The firmware's end of the link (link_port.h) on a fake socket: frames out,
// messages in, and the counters' snapshot.

#include "ugv/firmware/link_port.h"

#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "fakes.h"

namespace ugv::firmware {
namespace {

namespace mav = ugv::mavlink;
using testing::FakeClock;
using testing::FakeSocket;

mav::SecretKey Key() {
  mav::SecretKey k{};
  for (std::size_t i = 0; i < k.size(); ++i) k[i] = static_cast<std::uint8_t>(i * 7 + 1);
  return k;
}

mav::LinkConfig Firmware(bool require_signing = false) {
  mav::LinkConfig c;
  c.sysid = 1;
  c.key = Key();
  c.require_signing = require_signing;
  return c;
}

mav::LinkConfig Companion(bool with_key = true) {
  mav::LinkConfig c;
  c.sysid = 255;
  c.compid = 190;
  if (with_key) c.key = Key();
  return c;
}

std::vector<std::uint8_t> Pack(mav::Link& link, FakeClock& clock, const mav::Message& m) {
  std::array<std::uint8_t, mav::kMaxFrameLen> buf{};
  const std::size_t n = link.Pack(m, mav::SigningTimestampFromUnixUs(clock.UnixUs()), buf);
  return {buf.begin(), buf.begin() + static_cast<long>(n)};
}

TEST(LinkPort, ASentMessageIsOneSignedFrameFromOurSystem) {
  FakeClock clock;
  FakeSocket socket;
  LinkPort port(Firmware(), clock, socket);
  mav::Heartbeat hb;
  hb.custom_mode = 3;
  port.Send(hb);
  ASSERT_EQ(socket.sent.size(), 1u);
  mav::Link companion(Companion());
  int received = 0;
  companion.Receive(socket.sent[0], mav::SigningTimestampFromUnixUs(clock.UnixUs()),
                    [&](const mav::FrameView& f, const mav::Message& m) {
                      ++received;
                      EXPECT_EQ(f.sysid, 1);
                      EXPECT_TRUE(f.is_signed());
                      EXPECT_EQ(std::get<mav::Heartbeat>(m).custom_mode, 3u);
                    });
  EXPECT_EQ(received, 1);
  EXPECT_EQ(companion.stats().accepted, 1u);
}

TEST(LinkPort, ReceivedMessagesGoToTheHandlerAndAreCounted) {
  FakeClock clock;
  FakeSocket socket;
  LinkPort port(Firmware(), clock, socket);
  mav::Link companion(Companion());
  std::vector<std::uint8_t> datagram = Pack(companion, clock, mav::Heartbeat{});
  const std::vector<std::uint8_t> second = Pack(companion, clock, mav::ManualControl{});
  datagram.insert(datagram.end(), second.begin(), second.end());  // two frames in one datagram
  socket.incoming.push_back(datagram);
  std::vector<std::size_t> kinds;
  port.Receive(0, [&](const mav::FrameView& f, const mav::Message& m) {
    EXPECT_EQ(f.sysid, 255);
    kinds.push_back(m.index());
  });
  EXPECT_EQ(kinds, (std::vector<std::size_t>{mav::Message(mav::Heartbeat{}).index(),
                                             mav::Message(mav::ManualControl{}).index()}));
  EXPECT_EQ(port.stats().accepted, 2u);
  // Nothing arrived: nothing handled, the counters stay.
  port.Receive(0, [&](const mav::FrameView&, const mav::Message&) { ADD_FAILURE(); });
  EXPECT_EQ(port.stats().accepted, 2u);
}

TEST(LinkPort, TheSigningPolicyDropsUnsignedFramesAndTheParserCountsBadChecksums) {
  FakeClock clock;
  FakeSocket socket;
  LinkPort port(Firmware(/*require_signing=*/true), clock, socket);
  mav::Link unsigned_companion(Companion(/*with_key=*/false));
  socket.incoming.push_back(Pack(unsigned_companion, clock, mav::Heartbeat{}));
  std::vector<std::uint8_t> corrupt = Pack(unsigned_companion, clock, mav::Heartbeat{});
  corrupt[12] ^= 0xFF;  // a payload byte
  socket.incoming.push_back(corrupt);
  int handled = 0;
  auto count = [&](const mav::FrameView&, const mav::Message&) { ++handled; };
  port.Receive(0, count);
  port.Receive(0, count);
  EXPECT_EQ(handled, 0);
  EXPECT_EQ(port.stats().accepted, 0u);
  EXPECT_EQ(port.stats().dropped_unsigned, 1u);
  EXPECT_EQ(port.parser_stats().bad_checksum, 1u);
}

}  // namespace
}  // namespace ugv::firmware
