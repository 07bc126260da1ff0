// MAVLink v2 codec: checksum, framing, truncation, parser resynchronisation,
// signing policy.

#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "ugv/core/rng.h"
#include "ugv/mavlink/crc.h"
#include "ugv/mavlink/frame.h"
#include "ugv/mavlink/link.h"
#include "ugv/mavlink/messages.h"
#include "ugv/mavlink/signing.h"

namespace ugv::mavlink {
namespace {

std::vector<std::uint8_t> PackOne(Link& link, const Message& m, std::uint64_t ts = 1000) {
  std::array<std::uint8_t, kMaxFrameLen> buf{};
  const std::size_t n = link.Pack(m, ts, buf);
  return {buf.begin(), buf.begin() + n};
}

std::vector<Message> ReceiveAll(Link& link, const std::vector<std::uint8_t>& bytes,
                                std::uint64_t ts = 1000) {
  std::vector<Message> out;
  link.Receive(bytes, ts, [&](const FrameView&, const Message& m) { out.push_back(m); });
  return out;
}

SecretKey TestKey(std::uint8_t base) {
  SecretKey k{};
  for (std::size_t i = 0; i < k.size(); ++i) k[i] = static_cast<std::uint8_t>(base + i);
  return k;
}

TEST(MavlinkCrc, McrF4xxCheckValueOf123456789) {
  // The catalogued check value of CRC-16/MCRF4XX.
  const char* s = "123456789";
  EXPECT_EQ(CrcAccumulate(reinterpret_cast<const std::uint8_t*>(s), 9, kCrcInit), 0x6F91);
}

TEST(MavlinkCrc, CrcExtraMatchesCommonXmlForIdsNotStaticallyChecked) {
  // The static_asserts at the Message list already pin every value (the
  // common.xml ones and the dialect's); this spells a dialect field list out by
  // hand, independently of the description in messages.h.
  EXPECT_EQ(UgvMagHeading::kCrcExtra,
            ComputeCrcExtra("UGV_MAG_HEADING", {{"uint64_t", "time_usec"},
                                                {"float", "heading_rad"},
                                                {"float", "mag_x_ut"},
                                                {"float", "mag_y_ut"},
                                                {"uint8_t", "calibrated"}}));
  std::uint8_t extra = 0;
  EXPECT_TRUE(KnownCrcExtra(0, &extra));
  EXPECT_EQ(extra, 50);
  EXPECT_FALSE(KnownCrcExtra(12345, &extra));
}

TEST(MavlinkFrame, HeartbeatGoldenBytes) {
  // Golden frame computed independently (node-mavlink 2.3, sysid 1, compid 1, seq 0).
  Link link({});
  Heartbeat hb;
  hb.custom_mode = 0;
  hb.type = kMavTypeGroundRover;
  hb.autopilot = kMavAutopilotGeneric;
  hb.base_mode = kModeFlagCustomModeEnabled;
  hb.system_status = kMavStateStandby;
  const auto bytes = PackOne(link, hb);
  const std::vector<std::uint8_t> golden = {0xfd, 0x09, 0x00, 0x00, 0x00, 0x01, 0x01,
                                            0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
                                            0x0a, 0x00, 0x01, 0x03, 0x03, 0x60, 0x7b};
  EXPECT_EQ(bytes, golden);
}

TEST(MavlinkFrame, TrailingZerosAreTruncatedAndZeroFilledOnReceive) {
  Link tx({}), rx({});
  CommandLong c;
  c.command = kCmdComponentArmDisarm;
  c.param[0] = 1.0f;
  c.target_system = 0;  // trailing fields zero => truncated
  const auto bytes = PackOne(tx, c);
  EXPECT_EQ(bytes[1], 4 * 7 + 2) << "payload should end after the command field";
  const auto got = ReceiveAll(rx, bytes);
  ASSERT_EQ(got.size(), 1u);
  const auto& d = std::get<CommandLong>(got[0]);
  EXPECT_EQ(d.command, kCmdComponentArmDisarm);
  EXPECT_EQ(d.param[0], 1.0f);
  EXPECT_EQ(d.confirmation, 0);
}

TEST(MavlinkFrame, AllZeroPayloadKeepsOneByte) {
  Link tx({});
  const auto bytes = PackOne(tx, ManualControl{});
  EXPECT_EQ(bytes[1], 1);
}

TEST(MavlinkFrame, EveryMessageRoundTrips) {
  Link tx({}), rx({});
  Statustext st = Statustext::Make(kSeverityWarning, "link lost");
  HighresImu imu;
  imu.time_usec = 123456789012345ull;
  imu.gyro_rad_s = {0.1f, -0.2f, 0.3f};
  imu.mag_gauss = {0.2f, -0.1f, -0.4f};
  imu.id = 2;
  WheelDistance wd;
  wd.count = 2;
  wd.distance_m[0] = 1.25;
  wd.distance_m[1] = -0.5;
  SetActuatorControlTarget act;
  act.controls[0] = 0.45f;
  act.controls[1] = -0.3f;
  act.target_system = 1;
  ServoOutputRaw servo;
  servo.servo_raw[0] = 29000;
  servo.servo_raw[9] = 7;
  UgvTruth truth;
  truth.x_m = 1.5f;
  truth.psi_rad = -0.7f;
  const std::vector<Message> sent = {
      Heartbeat{},     SysStatus{}, imu, servo, CommandLong{},   CommandAck{},
      ManualControl{}, st,          wd,  act,   UgvMagHeading{}, truth};
  std::vector<std::uint8_t> stream;
  for (const auto& m : sent) {
    const auto b = PackOne(tx, m);
    stream.insert(stream.end(), b.begin(), b.end());
  }
  const auto got = ReceiveAll(rx, stream);
  ASSERT_EQ(got.size(), sent.size());
  EXPECT_EQ(std::get<Statustext>(got[7]).view(), "link lost");
  EXPECT_EQ(std::get<HighresImu>(got[2]).time_usec, imu.time_usec);
  EXPECT_EQ(std::get<HighresImu>(got[2]).gyro_rad_s, imu.gyro_rad_s);
  EXPECT_EQ(std::get<HighresImu>(got[2]).id, 2);
  EXPECT_EQ(std::get<WheelDistance>(got[8]).distance_m[1], -0.5);
  EXPECT_EQ(std::get<SetActuatorControlTarget>(got[9]).controls[1], -0.3f);
  EXPECT_EQ(std::get<ServoOutputRaw>(got[3]).servo_raw[9], 7);
  EXPECT_EQ(std::get<UgvTruth>(got[11]).psi_rad, -0.7f);
  for (std::size_t i = 0; i < sent.size(); ++i) EXPECT_EQ(got[i].index(), sent[i].index());
}

TEST(MavlinkParser, ResynchronisesOnGarbageAndPartialFrames) {
  Link tx({}), rx({});
  Rng rng(7);
  std::vector<std::uint8_t> stream;
  int valid = 0;
  for (int i = 0; i < 200; ++i) {
    const int garbage = static_cast<int>(rng.Uniform() * 40);
    for (int g = 0; g < garbage; ++g) {
      // Garbage that includes magic bytes to exercise resynchronisation.
      stream.push_back(rng.Uniform() < 0.2 ? kMagicV2
                                           : static_cast<std::uint8_t>(rng.Uniform() * 256));
    }
    Heartbeat hb;
    hb.custom_mode = static_cast<std::uint32_t>(i);
    const auto b = PackOne(tx, hb);
    stream.insert(stream.end(), b.begin(), b.end());
    ++valid;
  }
  // Feed in random pieces.
  std::vector<std::uint32_t> modes;
  std::size_t pos = 0;
  while (pos < stream.size()) {
    const std::size_t n = std::min<std::size_t>(1 + static_cast<std::size_t>(rng.Uniform() * 70),
                                                stream.size() - pos);
    rx.Receive(std::span(stream.data() + pos, n), 0, [&](const FrameView&, const Message& m) {
      if (const auto* h = std::get_if<Heartbeat>(&m)) modes.push_back(h->custom_mode);
    });
    pos += n;
  }
  ASSERT_EQ(modes.size(), static_cast<std::size_t>(valid));
  for (int i = 0; i < valid; ++i)
    EXPECT_EQ(modes[static_cast<std::size_t>(i)], static_cast<std::uint32_t>(i));
}

TEST(MavlinkParser, FrameWithUnknownIncompatFlagIsRejected) {
  Link tx({}), rx({});
  auto b = PackOne(tx, Heartbeat{});
  b[2] = 0x02;  // unknown incompat flag; fix the CRC so only the flag is wrong
  std::uint16_t crc = CrcAccumulate(b.data() + 1, kHeaderLen - 1 + b[1], kCrcInit);
  crc = CrcAccumulate(Heartbeat::kCrcExtra, crc);
  b[kHeaderLen + b[1]] = static_cast<std::uint8_t>(crc & 0xFF);
  b[kHeaderLen + b[1] + 1] = static_cast<std::uint8_t>(crc >> 8);
  EXPECT_TRUE(ReceiveAll(rx, b).empty());
  EXPECT_EQ(rx.parser_stats().bad_incompat, 1u);
}

TEST(MavlinkParser, CorruptedByteFailsChecksum) {
  Link tx({}), rx({});
  auto b = PackOne(tx, Heartbeat{});
  b[11] ^= 0x40;
  EXPECT_TRUE(ReceiveAll(rx, b).empty());
  EXPECT_EQ(rx.parser_stats().bad_checksum, 1u);
}

TEST(MavlinkSigning, ParseHexKeyAcceptsExactly64HexCharacters) {
  const std::string hex(64, 'a');
  ASSERT_TRUE(ParseHexKey(hex + "\n").has_value());
  EXPECT_EQ((*ParseHexKey(hex))[0], 0xAA);
  EXPECT_FALSE(ParseHexKey(hex.substr(1)).has_value());
  EXPECT_FALSE(ParseHexKey(std::string(63, 'a') + "g").has_value());
}

TEST(MavlinkSigning, TimestampEpochIs2015) {
  EXPECT_EQ(SigningTimestampFromUnixUs(kSigningEpochUnixS * 1'000'000 + 1000), 100u);
}

TEST(MavlinkSigning, SignedFrameIsAcceptedWithTheRightKey) {
  LinkConfig c;
  c.key = TestKey(1);
  c.require_signing = true;
  Link tx(c), rx(c);
  const auto b = PackOne(tx, Heartbeat{}, 5000);
  EXPECT_EQ(b[2] & kIncompatSigned, kIncompatSigned);
  EXPECT_EQ(b.size(), kHeaderLen + 9 + kChecksumLen + kSignatureLen);
  EXPECT_EQ(ReceiveAll(rx, b, 5000).size(), 1u);
}

TEST(MavlinkSigning, WrongKeyIsRejected) {
  LinkConfig a, b;
  a.key = TestKey(1);
  b.key = TestKey(2);
  b.require_signing = true;
  Link tx(a), rx(b);
  EXPECT_TRUE(ReceiveAll(rx, PackOne(tx, Heartbeat{})).empty());
  EXPECT_EQ(rx.stats().dropped_bad_signature, 1u);
}

TEST(MavlinkSigning, UnsignedIsDroppedOnlyWhenRequired) {
  Link tx({});
  LinkConfig optional, required;
  optional.key = required.key = TestKey(3);
  required.require_signing = true;
  Link rx_optional(optional), rx_required(required);
  const auto b = PackOne(tx, Heartbeat{});
  EXPECT_EQ(ReceiveAll(rx_optional, b).size(), 1u);
  EXPECT_TRUE(ReceiveAll(rx_required, b).empty());
  EXPECT_EQ(rx_required.stats().dropped_unsigned, 1u);
}

TEST(MavlinkSigning, ReplayedFrameIsRejected) {
  LinkConfig c;
  c.key = TestKey(4);
  c.require_signing = true;
  Link tx(c), rx(c);
  const auto b = PackOne(tx, Heartbeat{}, 1000);
  EXPECT_EQ(ReceiveAll(rx, b, 1000).size(), 1u);
  EXPECT_TRUE(ReceiveAll(rx, b, 1000).empty());
  EXPECT_EQ(rx.stats().dropped_replayed, 1u);
}

TEST(MavlinkSigning, NewStreamOlderThanOneMinuteIsStale) {
  LinkConfig c;
  c.key = TestKey(5);
  c.require_signing = true;
  Link tx(c), rx(c);
  const std::uint64_t now = 100'000'000;
  const auto old = PackOne(tx, Heartbeat{}, now - kNewStreamWindow - 1);
  EXPECT_TRUE(ReceiveAll(rx, old, now).empty());
  EXPECT_EQ(rx.stats().dropped_stale, 1u);
  Link tx2(c);
  EXPECT_EQ(ReceiveAll(rx, PackOne(tx2, Heartbeat{}, now - kNewStreamWindow + 10), now).size(), 1u);
}

TEST(MavlinkSigning, SenderTimestampsStrictlyIncreaseAtTheSameClock) {
  FrameSigner s(TestKey(6), 0);
  std::array<std::uint8_t, kMaxFrameLen> buf{};
  std::array<std::uint8_t, 9> payload{};
  payload[0] = 1;
  const std::size_t n =
      SerializeFrame({}, Heartbeat::kId, payload, Heartbeat::kCrcExtra, true, buf);
  const std::uint64_t t1 = s.Sign(std::span(buf.data(), n), 777);
  const std::uint64_t t2 = s.Sign(std::span(buf.data(), n), 777);
  EXPECT_EQ(t1, 777u);
  EXPECT_EQ(t2, 778u);
  EXPECT_EQ(SignatureTimestamp(buf.data() + n - kSignatureLen), 778u);
}

TEST(MavlinkSigning, TamperedPayloadFailsSignatureEvenWithFixedChecksum) {
  LinkConfig c;
  c.key = TestKey(7);
  c.require_signing = true;
  Link tx(c), rx(c);
  CommandLong cmd;
  cmd.command = kCmdComponentArmDisarm;
  cmd.param[0] = 1;
  auto b = PackOne(tx, cmd);
  b[kHeaderLen] ^= 0x01;  // change param1, then repair the checksum like an attacker would
  std::uint16_t crc = CrcAccumulate(b.data() + 1, kHeaderLen - 1 + b[1], kCrcInit);
  crc = CrcAccumulate(CommandLong::kCrcExtra, crc);
  b[kHeaderLen + b[1]] = static_cast<std::uint8_t>(crc & 0xFF);
  b[kHeaderLen + b[1] + 1] = static_cast<std::uint8_t>(crc >> 8);
  EXPECT_TRUE(ReceiveAll(rx, b).empty());
  EXPECT_EQ(rx.stats().dropped_bad_signature, 1u);
}

// --- STATUSTEXT chunking (MAVLink 2 id / chunk_seq). ---

std::string Text(std::size_t n) {
  std::string t;
  for (std::size_t i = 0; i < n; ++i) t += static_cast<char>('a' + (i * 7 + i / 26) % 26);
  return t;
}

/// Sends the chunks over the wire (truncation and zero-fill included) and reassembles.
std::vector<std::string> OverTheWire(const std::vector<Statustext>& chunks) {
  Link tx({}), rx({});
  StatustextAssembler texts;
  std::vector<std::string> out;
  for (const Statustext& c : chunks) {
    rx.Receive(PackOne(tx, c), 1000, [&](const FrameView& f, const Message& m) {
      for (auto& t : texts.Add(f.sysid, f.compid, std::get<Statustext>(m))) out.push_back(t.text);
    });
  }
  return out;
}

std::vector<Statustext> Split(std::string_view text, std::uint16_t id = 7,
                              std::size_t capacity = 16) {
  std::vector<Statustext> buf(capacity);
  buf.resize(SplitStatustext(kSeverityWarning, text, id, buf));
  return buf;
}

TEST(MavlinkStatustext, LongTextsGoOutInChunksAndComeBackWhole) {
  for (std::size_t n : {0u, 1u, 49u, 50u, 51u, 99u, 100u, 101u, 149u, 150u, 151u, 399u}) {
    const std::string text = Text(n);
    const std::vector<Statustext> chunks = Split(text);
    if (n <= 50) {
      ASSERT_EQ(chunks.size(), 1u) << n;
      EXPECT_EQ(chunks[0].id, 0) << "a text that fits is not chunked";
    } else {
      ASSERT_EQ(chunks.size(), n / 50 + 1) << n;
      for (std::size_t i = 0; i < chunks.size(); ++i) {
        EXPECT_EQ(chunks[i].id, 7);
        EXPECT_EQ(chunks[i].chunk_seq, i);
        EXPECT_EQ(chunks[i].severity, kSeverityWarning);
        EXPECT_EQ(chunks[i].has_terminator(), i + 1 == chunks.size())
            << "only the last chunk holds a NUL";
      }
    }
    const std::vector<std::string> got = OverTheWire(chunks);
    ASSERT_EQ(got.size(), 1u) << n;
    EXPECT_EQ(got[0], text) << n;
  }
}

TEST(MavlinkStatustext, TextBeyondTheChunkBudgetIsCutWithAMark) {
  const std::string text = Text(1000);
  const std::vector<Statustext> chunks = Split(text, 3, 8);
  ASSERT_EQ(chunks.size(), 8u);
  const std::vector<std::string> got = OverTheWire(chunks);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].size(), 8u * 50 - 1);
  EXPECT_EQ(got[0].substr(0, 396), text.substr(0, 396));
  EXPECT_EQ(got[0].substr(396), "...");
  // A long text without an id (or room for one chunk) is one cut message.
  const std::vector<Statustext> one = Split(text, 0);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].id, 0);
  EXPECT_EQ(one[0].view(), text.substr(0, 47) + "...");
}

TEST(MavlinkStatustext, LostChunkIsMarkedAndDuplicatesAreIgnored) {
  const std::string text = Text(160);  // 4 chunks
  std::vector<Statustext> chunks = Split(text);
  ASSERT_EQ(chunks.size(), 4u);
  std::vector<Statustext> lossy = {chunks[0], chunks[0], chunks[2], chunks[3]};
  const std::vector<std::string> got = OverTheWire(lossy);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], text.substr(0, 50) + "..." + text.substr(100));
}

TEST(MavlinkStatustext, SendersAndIdsAreReassembledApart) {
  StatustextAssembler texts;
  const std::string a = Text(120), b = std::string(70, 'B');
  const std::vector<Statustext> ca = Split(a, 1), cb = Split(b, 1);  // the same id, two senders
  std::vector<std::string> out;
  auto add = [&](std::uint8_t sysid, const Statustext& m) {
    for (auto& t : texts.Add(sysid, 1, m)) out.push_back(t.text);
  };
  add(1, ca[0]);
  add(2, cb[0]);
  add(1, Statustext::Make(kSeverityInfo, "short"));  // not chunked: given out at once
  add(1, ca[1]);
  add(2, cb[1]);
  add(1, ca[2]);
  EXPECT_EQ(out, (std::vector<std::string>{"short", b, a}));
}

TEST(MavlinkStatustext, IncompleteTextsAreGivenOutWhenTooManyWait) {
  StatustextAssembler texts;
  std::vector<std::string> out;
  for (std::uint16_t id = 1; id <= StatustextAssembler::kMaxPending + 1; ++id) {
    const std::vector<Statustext> c = Split(Text(80), id);
    for (auto& t : texts.Add(1, 1, c[0])) out.push_back(t.text);  // the last chunk never comes
  }
  ASSERT_EQ(out.size(), 1u) << "the oldest gives way to the newest";
  EXPECT_EQ(out[0], Text(50) + "...");
}

}  // namespace
}  // namespace ugv::mavlink
