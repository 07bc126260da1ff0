// The generated MAVLink payload codec (codec.h): checksum tables, wire layout
// by MAVLink's ordering rule, CRC_EXTRA of every description against the
// published values, round trips of every message, zero-fill of truncated
// payloads.

#include "ugv/mavlink/codec.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "ugv/core/rng.h"
#include "ugv/mavlink/crc.h"
#include "ugv/mavlink/link.h"
#include "ugv/mavlink/messages.h"

namespace ugv::mavlink {
namespace {

/// Calls f(std::type_identity<M>{}) for every message of the Message list.
template <class F>
void ForEachMessage(F&& f) {
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    (f(std::type_identity<std::variant_alternative_t<I, Message>>{}), ...);
  }
  (std::make_index_sequence<std::variant_size_v<Message>>{});
}

/// Payload offset of the wire field `name` of M, or -1.
template <class M>
int OffsetOf(std::string_view name) {
  using L = Layout<M>;
  const auto all = L::kFields.all();
  const auto names = [&]<std::size_t... I>(std::index_sequence<I...>) {
    return std::array<std::string_view, L::kCount>{std::get<I>(all).name...};
  }
  (std::make_index_sequence<L::kCount>{});
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(L::kOffset[i]);
  }
  return -1;
}

/// Fills the field F of `m` with bytes from `rng`; each byte is zero with
/// probability `zero_p` (so that truncation is exercised), else non-zero.
template <class F, class M>
void FillField(M& m, Rng& rng, double zero_p) {
  auto* p = static_cast<std::uint8_t*>(F::Data(m));
  for (std::size_t b = 0; b < F::kSize; ++b) {
    p[b] = rng.Uniform() < zero_p ? 0 : static_cast<std::uint8_t>(1 + rng.Uniform() * 254.99);
  }
}

/// FillField for every described field of `m`.
template <class M>
void FillFields(M& m, Rng& rng, double zero_p) {
  using L = Layout<M>;
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    (FillField<typename L::template FieldAt<I>>(m, rng, zero_p), ...);
  }
  (std::make_index_sequence<L::kCount>{});
}

/// The untruncated payload of `m`, as EncodeFields writes it.
template <class M>
std::vector<std::uint8_t> Payload(const M& m) {
  std::vector<std::uint8_t> p(Layout<M>::kMaxLength);
  EncodeFields(m, p.data());
  return p;
}

std::vector<std::uint8_t> PackOne(Link& link, const Message& m) {
  std::array<std::uint8_t, kMaxFrameLen> buf{};
  const std::size_t n = link.Pack(m, 1000, buf);
  return {buf.begin(), buf.begin() + n};
}

TEST(MavlinkCodecCrc, SlicedChecksumEqualsTheBitwiseOne) {
  Rng rng(11);
  std::vector<std::uint8_t> data(300);
  for (auto& b : data) b = static_cast<std::uint8_t>(rng.Uniform() * 256);
  for (std::size_t n = 0; n <= data.size(); ++n) {
    for (std::size_t start : {0u, 1u, 3u}) {
      if (start + n > data.size()) continue;
      const auto init = static_cast<std::uint16_t>(rng.Uniform() * 65536);
      std::uint16_t bitwise = init;
      for (std::size_t i = 0; i < n; ++i) bitwise = CrcAccumulate(data[start + i], bitwise);
      ASSERT_EQ(CrcAccumulate(data.data() + start, n, init), bitwise)
          << "n " << n << " start " << start;
    }
  }
}

TEST(MavlinkCodecCrc, ConstantEvaluationUsesTheReferenceForm) {
  static constexpr std::uint8_t kCheck[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  static_assert(CrcAccumulate(kCheck, 9, kCrcInit) == 0x6F91);
  EXPECT_EQ(CrcAccumulate(kCheck, 9, kCrcInit), 0x6F91);
}

TEST(MavlinkCodecCrc, CrcExtraOfEveryDescriptionIsThePublishedValue) {
  // (id, name, CRC_EXTRA, base length, length with every extension) from
  // common.xml / minimal.xml; the dialect's values as docs/firmware.md lists
  // them. Where the struct leaves later extensions out (SYS_STATUS,
  // MANUAL_CONTROL), the full length is this project's.
  struct Published {
    std::uint32_t id;
    std::string_view name;
    std::uint8_t crc_extra;
    std::size_t base_length, max_length;
  };
  const std::vector<Published> published = {
      {0, "HEARTBEAT", 50, 9, 9},
      {1, "SYS_STATUS", 124, 31, 31},
      {105, "HIGHRES_IMU", 93, 62, 63},
      {36, "SERVO_OUTPUT_RAW", 222, 21, 37},
      {76, "COMMAND_LONG", 152, 33, 33},
      {77, "COMMAND_ACK", 143, 3, 10},
      {69, "MANUAL_CONTROL", 243, 11, 18},
      {253, "STATUSTEXT", 83, 51, 54},
      {9000, "WHEEL_DISTANCE", 113, 137, 137},
      {139, "SET_ACTUATOR_CONTROL_TARGET", 168, 43, 43},
      {52000, "UGV_MAG_HEADING", 223, 21, 21},
      {52001, "UGV_TRUTH", 91, 36, 36},
  };
  std::size_t seen = 0;
  ForEachMessage([&]<class M>(std::type_identity<M>) {
    SCOPED_TRACE(std::string(M::kName));
    const auto it = std::find_if(published.begin(), published.end(),
                                 [](const Published& p) { return p.id == M::kId; });
    ASSERT_NE(it, published.end()) << "a listed message without a published row";
    ++seen;
    EXPECT_EQ(M::kName, it->name);
    EXPECT_EQ(Layout<M>::kCrcExtra, it->crc_extra);
    EXPECT_EQ(M::kCrcExtra, it->crc_extra);
    EXPECT_EQ(Layout<M>::kBaseLength, it->base_length);
    EXPECT_EQ(Layout<M>::kMaxLength, it->max_length);
    std::uint8_t extra = 0;
    EXPECT_TRUE(KnownCrcExtra(M::kId, &extra));
    EXPECT_EQ(extra, it->crc_extra);
    EXPECT_EQ(MessageName(M::kId), it->name);
  });
  EXPECT_EQ(seen, published.size());
  std::uint8_t extra = 0;
  EXPECT_FALSE(KnownCrcExtra(2, &extra));
  EXPECT_EQ(MessageName(2), "UNKNOWN");
}

TEST(MavlinkCodecLayout, BaseFieldsAreSortedBySizeStablyAndExtensionsFollow) {
  // HEARTBEAT is defined type, autopilot, base_mode, custom_mode, ...: the
  // uint32_t goes first, the uint8_t keep their order.
  EXPECT_EQ(OffsetOf<Heartbeat>("custom_mode"), 0);
  EXPECT_EQ(OffsetOf<Heartbeat>("type"), 4);
  EXPECT_EQ(OffsetOf<Heartbeat>("autopilot"), 5);
  EXPECT_EQ(OffsetOf<Heartbeat>("base_mode"), 6);
  EXPECT_EQ(OffsetOf<Heartbeat>("system_status"), 7);
  EXPECT_EQ(OffsetOf<Heartbeat>("mavlink_version"), 8);
  // Extensions are not sorted: servo9_raw comes after the base port byte.
  EXPECT_EQ(OffsetOf<ServoOutputRaw>("time_usec"), 0);
  EXPECT_EQ(OffsetOf<ServoOutputRaw>("servo1_raw"), 4);
  EXPECT_EQ(OffsetOf<ServoOutputRaw>("servo8_raw"), 18);
  EXPECT_EQ(OffsetOf<ServoOutputRaw>("port"), 20);
  EXPECT_EQ(OffsetOf<ServoOutputRaw>("servo9_raw"), 21);
  EXPECT_EQ(OffsetOf<ServoOutputRaw>("servo16_raw"), 35);
  EXPECT_EQ(OffsetOf<CommandAck>("result"), 2);
  EXPECT_EQ(OffsetOf<CommandAck>("progress"), 3);
  EXPECT_EQ(OffsetOf<CommandAck>("result_param2"), 4);
  EXPECT_EQ(OffsetOf<CommandAck>("target_component"), 9);
  EXPECT_EQ(OffsetOf<ManualControl>("target"), 10);
  EXPECT_EQ(OffsetOf<ManualControl>("buttons2"), 11);
  EXPECT_EQ(OffsetOf<ManualControl>("t"), 16);
  // Arrays sort by their element type: double distance[16] before uint8_t count.
  EXPECT_EQ(OffsetOf<WheelDistance>("distance"), 8);
  EXPECT_EQ(OffsetOf<WheelDistance>("count"), 136);
  EXPECT_EQ(OffsetOf<SetActuatorControlTarget>("controls"), 8);
  EXPECT_EQ(OffsetOf<SetActuatorControlTarget>("group_mlx"), 40);
  EXPECT_EQ(OffsetOf<Statustext>("text"), 1);
}

/// A message outside the Message list, for the layout rule alone: every size
/// class, arrays, an element-mapped array and extensions, defined out of order.
struct LayoutProbe {
  static constexpr std::uint32_t kId = 60000;
  static constexpr std::string_view kName = "LAYOUT_PROBE";
  std::uint8_t a = 0;
  std::int16_t b = 0;
  std::array<char, 5> c{};
  double d = 0;
  std::array<std::uint32_t, 2> e{};  ///< e1, e2 as scalar wire fields
  std::int64_t f = 0;
  std::uint8_t g = 0;        ///< extension
  std::uint64_t h = 0;       ///< extension: not sorted before g
  std::array<float, 3> i{};  ///< extension
  static constexpr auto Fields() {
    using M = LayoutProbe;
    return FieldList(Base(Field<&M::a>("a"), Field<&M::b>("b"), Field<&M::c>("c"),
                          Field<&M::d>("d"), Elements<&M::e>("e1", "e2"), Field<&M::f>("f")),
                     Extensions(Field<&M::g>("g"), Field<&M::h>("h"), Field<&M::i>("i")));
  }
  // The expected wire order d, f (8), e1, e2 (4), b (2), a, c (1): CRC_EXTRA
  // from that order, written out independently of the codec.
  static constexpr std::uint8_t kCrcExtra = ComputeCrcExtra("LAYOUT_PROBE", {{"double", "d"},
                                                                             {"int64_t", "f"},
                                                                             {"uint32_t", "e1"},
                                                                             {"uint32_t", "e2"},
                                                                             {"int16_t", "b"},
                                                                             {"uint8_t", "a"},
                                                                             {"char", "c", 5}});
};
static_assert(CheckMessage<LayoutProbe>());

TEST(MavlinkCodecLayout, ProbeMessageFollowsTheOrderingRule) {
  using L = Layout<LayoutProbe>;
  EXPECT_EQ(OffsetOf<LayoutProbe>("d"), 0);
  EXPECT_EQ(OffsetOf<LayoutProbe>("f"), 8);
  EXPECT_EQ(OffsetOf<LayoutProbe>("e1"), 16);
  EXPECT_EQ(OffsetOf<LayoutProbe>("e2"), 20);
  EXPECT_EQ(OffsetOf<LayoutProbe>("b"), 24);
  EXPECT_EQ(OffsetOf<LayoutProbe>("a"), 26);
  EXPECT_EQ(OffsetOf<LayoutProbe>("c"), 27);
  EXPECT_EQ(OffsetOf<LayoutProbe>("g"), 32);
  EXPECT_EQ(OffsetOf<LayoutProbe>("h"), 33);
  EXPECT_EQ(OffsetOf<LayoutProbe>("i"), 41);
  EXPECT_EQ(L::kBaseLength, 32u);
  EXPECT_EQ(L::kMaxLength, 53u);
  // Little endian at the computed offsets.
  LayoutProbe p;
  p.b = -2;
  p.e[1] = 0x01020304;
  p.h = 0x1122334455667788ull;
  std::array<std::uint8_t, L::kMaxLength> out{};
  EncodeFields(p, out.data());
  EXPECT_EQ(out[24], 0xFE);
  EXPECT_EQ(out[25], 0xFF);
  EXPECT_EQ(out[20], 0x04);
  EXPECT_EQ(out[23], 0x01);
  EXPECT_EQ(out[33], 0x88);
  EXPECT_EQ(out[40], 0x11);
}

TEST(MavlinkCodecRoundTrip, EveryMessageRoundTripsThroughFrames) {
  Rng rng(3);
  for (double zero_p : {0.0, 0.3, 0.9}) {
    ForEachMessage([&]<class M>(std::type_identity<M>) {
      SCOPED_TRACE(std::string(M::kName) + " zero_p " + std::to_string(zero_p));
      for (int rep = 0; rep < 20; ++rep) {
        M sent;
        FillFields(sent, rng, zero_p);
        Link tx({}), tx_typed({}), rx({});
        const std::vector<std::uint8_t> frame = PackOne(tx, sent);
        // The typed overload writes the same frame as the Message one.
        std::array<std::uint8_t, kMaxFrameLen> buf{};
        const std::size_t n = tx_typed.Pack(sent, 1000, buf);
        ASSERT_EQ(std::vector<std::uint8_t>(buf.begin(), buf.begin() + n), frame);
        // EncodePayload of the Message and of the type agree too.
        std::array<std::uint8_t, kMaxPayloadLen> p1{}, p2{};
        const EncodedPayload e1 = EncodePayload(Message(sent), p1);
        const EncodedPayload e2 = EncodePayload(sent, p2);
        EXPECT_EQ(e1.msgid, M::kId);
        EXPECT_EQ(e1.crc_extra, M::kCrcExtra);
        EXPECT_EQ(e1.length, Layout<M>::kMaxLength);
        EXPECT_EQ(e2.length, e1.length);
        EXPECT_EQ(p1, p2);
        std::vector<Message> got;
        rx.Receive(frame, 1000, [&](const FrameView&, const Message& m) { got.push_back(m); });
        ASSERT_EQ(got.size(), 1u);
        const M* back = std::get_if<M>(&got[0]);
        ASSERT_NE(back, nullptr);
        EXPECT_EQ(Payload(*back), Payload(sent)) << "every described field survives";
      }
    });
  }
}

TEST(MavlinkCodecTruncation, TrailingZerosAreCutDownToOneByte) {
  ForEachMessage([&]<class M>(std::type_identity<M>) {
    SCOPED_TRACE(std::string(M::kName));
    Rng rng(M::kId + 1);
    for (std::size_t last = 0; last < Layout<M>::kMaxLength; ++last) {
      // Non-zero bytes up to `last`, zeros after it: the frame ends at `last`.
      M m;
      FillFields(m, rng, 0.0);
      std::vector<std::uint8_t> full = Payload(m);
      std::fill(full.begin() + static_cast<std::ptrdiff_t>(last) + 1, full.end(), 0);
      M cut;
      DecodeFields(full.data(), full.size(), cut);
      Link tx({});
      const std::vector<std::uint8_t> frame = PackOne(tx, cut);
      ASSERT_EQ(frame[1], last + 1);
      ASSERT_EQ(std::memcmp(frame.data() + kHeaderLen, full.data(), last + 1), 0);
    }
  });
  const std::uint8_t zeros[20] = {};
  EXPECT_EQ(TruncatedLength(zeros, 20), 1u);
  EXPECT_EQ(TruncatedLength(zeros, 1), 1u);
}

TEST(MavlinkCodecTruncation, TruncatedPayloadsDecodeWithZeroFilledTails) {
  ForEachMessage([&]<class M>(std::type_identity<M>) {
    SCOPED_TRACE(std::string(M::kName));
    Rng rng(M::kId + 7);
    M m;
    FillFields(m, rng, 0.0);
    const std::vector<std::uint8_t> full = Payload(m);
    // Every received length, from none to the full payload plus bytes of
    // extensions this side does not know (a newer sender).
    std::vector<std::uint8_t> wire = full;
    for (int i = 0; i < 12; ++i) wire.push_back(0xA5);
    for (std::size_t len = 0; len <= wire.size(); ++len) {
      FrameView f;
      f.msgid = M::kId;
      // A copy of exactly `len` bytes, so reading past it is a sanitizer error.
      std::vector<std::uint8_t> received(wire.begin(),
                                         wire.begin() + static_cast<std::ptrdiff_t>(len));
      f.payload = received.data();
      f.payload_len = static_cast<std::uint8_t>(len);
      const std::optional<Message> d = DecodeMessage(f);
      ASSERT_TRUE(d.has_value());
      const M* back = std::get_if<M>(&*d);
      ASSERT_NE(back, nullptr);
      const std::vector<std::uint8_t> again = Payload(*back);
      for (std::size_t i = 0; i < full.size(); ++i) {
        ASSERT_EQ(again[i], i < len ? full[i] : 0) << "len " << len << " byte " << i;
      }
    }
  });
}

TEST(MavlinkCodecTruncation, ShortFrameOnTheWireDecodesWithZeroExtensions) {
  // A sender that knows no extensions: HIGHRES_IMU with its 62 base bytes.
  HighresImu imu;
  imu.time_usec = 42;
  imu.fields_updated = 0x1FF;
  imu.id = 3;
  std::vector<std::uint8_t> payload = Payload(imu);
  payload.resize(Layout<HighresImu>::kBaseLength);
  std::array<std::uint8_t, kMaxFrameLen> buf{};
  const std::size_t n =
      SerializeFrame({}, HighresImu::kId, payload, HighresImu::kCrcExtra, false, buf);
  Link rx({});
  std::vector<Message> got;
  rx.Receive(std::span(buf.data(), n), 0,
             [&](const FrameView&, const Message& m) { got.push_back(m); });
  ASSERT_EQ(got.size(), 1u);
  const auto& d = std::get<HighresImu>(got[0]);
  EXPECT_EQ(d.time_usec, 42u);
  EXPECT_EQ(d.fields_updated, 0x1FF);
  EXPECT_EQ(d.id, 0) << "the missing extension reads as zero";
}

}  // namespace
}  // namespace ugv::mavlink
