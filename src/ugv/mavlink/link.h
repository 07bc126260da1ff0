#pragma once
// A MAVLink v2 endpoint without I/O: the client API shared by the firmware,
// the companion and tests. It packs messages into (optionally signed) frames
// with a running sequence number, and turns received bytes into decoded,
// policy-checked messages. The transport (UDP socket, serial port) is the
// caller's.
//
// Signing policy:
//   key  | require_signing | signed frame              | unsigned frame
//   no   | -               | accepted, not verified    | accepted
//   yes  | false           | verified (bad => dropped) | accepted
//   yes  | true            | verified (bad => dropped) | dropped
//
// Thread use: Pack (sender state) and Receive (parser and verifier state) touch
// disjoint members, so one sending thread and one receiving thread may share a
// Link; neither call is reentrant.

#include <cstdint>
#include <optional>
#include <span>

#include "ugv/mavlink/frame.h"
#include "ugv/mavlink/messages.h"
#include "ugv/mavlink/signing.h"

namespace ugv::mavlink {

struct LinkConfig {
  std::uint8_t sysid = 1;
  std::uint8_t compid = kCompIdAutopilot1;
  std::optional<SecretKey> key;  ///< signs outgoing frames and verifies incoming ones
  std::uint8_t link_id = 0;
  bool require_signing = false;  ///< drop unsigned frames (needs a key)
};

struct LinkStats {
  std::uint64_t accepted = 0;
  std::uint64_t dropped_unsigned = 0;
  std::uint64_t dropped_bad_signature = 0;
  std::uint64_t dropped_replayed = 0;
  std::uint64_t dropped_stale = 0;
  std::uint64_t undecodable = 0;  ///< valid frame of a message this library does not decode
};

class Link {
 public:
  explicit Link(const LinkConfig& config);

  /// Serialises `message` (signed when a key is configured) into `out`;
  /// returns the frame length. now_ts: signing time (SigningTimestampFromUnixUs).
  std::size_t Pack(const Message& message, std::uint64_t now_ts,
                   std::span<std::uint8_t, kMaxFrameLen> out);
  /// The same for a message of known type: encoded straight into `out`
  /// without building a Message first.
  template <MessageType M>
  std::size_t Pack(const M& message, std::uint64_t now_ts,
                   std::span<std::uint8_t, kMaxFrameLen> out) {
    const EncodedPayload e =
        EncodePayload(message, out.template subspan<kHeaderLen, kMaxPayloadLen>());
    return Finish(e, now_ts, out);
  }

  /// Parses `bytes` (any split) and calls on_message(const FrameView&, const Message&)
  /// for each frame that passes the checksum and the signing policy.
  template <class OnMessage>
  void Receive(std::span<const std::uint8_t> bytes, std::uint64_t now_ts, OnMessage&& on_message) {
    parser_.Parse(bytes, [&](const FrameView& f) {
      if (!Admit(f, now_ts)) return;
      const std::optional<Message> m = DecodeMessage(f);
      if (!m) {
        ++stats_.undecodable;
        return;
      }
      ++stats_.accepted;
      on_message(f, *m);
    });
  }

  const LinkStats& stats() const { return stats_; }
  const ParserStats& parser_stats() const { return parser_.stats(); }
  const LinkConfig& config() const { return config_; }

 private:
  bool Admit(const FrameView& f, std::uint64_t now_ts);
  /// Header, checksum and signature of a payload encoded at out[kHeaderLen...].
  std::size_t Finish(const EncodedPayload& e, std::uint64_t now_ts,
                     std::span<std::uint8_t, kMaxFrameLen> out);

  LinkConfig config_;
  std::uint8_t seq_ = 0;
  std::optional<FrameSigner> signer_;
  std::optional<SignatureVerifier> verifier_;
  FrameParser parser_;
  LinkStats stats_;
};

}  // namespace ugv::mavlink
