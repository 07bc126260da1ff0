#pragma once
// MAVLink v2 framing (https://mavlink.io/en/guide/serialization.html):
//
//   magic 0xFD | len | incompat_flags | compat_flags | seq | sysid | compid |
//   msgid (3 bytes, little endian) | payload (len bytes) | checksum (2 bytes) |
//   [signature block, 13 bytes, when incompat_flags & 0x01]
//
// The checksum is CRC-16/MCRF4XX over bytes 1..9 of the header and the payload,
// then the message's CRC_EXTRA. On send, trailing zero bytes of the payload are
// truncated (at least one byte stays); on receive, missing bytes read as zero.
// A frame with an incompatibility flag other than "signed" must be rejected.
//
// No heap allocation, no OS dependency: usable on a microcontroller.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace ugv::mavlink {

inline constexpr std::uint8_t kMagicV2 = 0xFD;
inline constexpr std::size_t kHeaderLen = 10;  ///< including the magic byte
inline constexpr std::size_t kChecksumLen = 2;
inline constexpr std::size_t kSignatureLen = 13;  ///< link id + 48-bit timestamp + 48-bit signature
inline constexpr std::size_t kMaxPayloadLen = 255;
inline constexpr std::size_t kMaxFrameLen =
    kHeaderLen + kMaxPayloadLen + kChecksumLen + kSignatureLen;
inline constexpr std::uint8_t kIncompatSigned = 0x01;
inline constexpr std::uint8_t kKnownIncompatFlags = kIncompatSigned;

/// Header fields the sender chooses.
struct FrameHeader {
  std::uint8_t seq = 0;
  std::uint8_t sysid = 1;
  std::uint8_t compid = 1;
  std::uint8_t compat_flags = 0;
};

/// A received frame; payload and raw point into the parser's buffer and stay
/// valid until the next call on the parser.
struct FrameView {
  std::uint8_t seq = 0, sysid = 0, compid = 0;
  std::uint8_t incompat_flags = 0, compat_flags = 0;
  std::uint32_t msgid = 0;
  const std::uint8_t* payload = nullptr;
  std::uint8_t payload_len = 0;
  const std::uint8_t* raw = nullptr;  ///< the whole frame, magic to the last signature byte
  std::size_t raw_len = 0;

  bool is_signed() const { return (incompat_flags & kIncompatSigned) != 0; }
  /// The signature block (13 bytes) or nullptr when unsigned.
  const std::uint8_t* signature_block() const {
    return is_signed() ? raw + raw_len - kSignatureLen : nullptr;
  }
};

/// CRC_EXTRA lookup for the parser: false when the message id is unknown.
using CrcExtraLookup = bool (*)(std::uint32_t msgid, std::uint8_t* crc_extra);

/// Writes an unsigned frame into `out` (needs kMaxFrameLen bytes at most) and
/// returns its length. When `reserve_signature` is set, the signed flag is set
/// before the checksum is computed and 13 zero bytes are appended for the
/// signer to fill in (see signing.h). The payload is truncated of trailing zeros.
std::size_t SerializeFrame(const FrameHeader& header, std::uint32_t msgid,
                           std::span<const std::uint8_t> payload, std::uint8_t crc_extra,
                           bool reserve_signature, std::span<std::uint8_t, kMaxFrameLen> out);

/// SerializeFrame for a payload already written in place: `payload_len`
/// (untruncated) bytes at out[kHeaderLen...], as the message encoders write
/// them, so packing copies no payload. Truncates, writes the header, then one
/// checksum pass over header and payload.
std::size_t FinishFrame(const FrameHeader& header, std::uint32_t msgid, std::size_t payload_len,
                        std::uint8_t crc_extra, bool reserve_signature,
                        std::span<std::uint8_t, kMaxFrameLen> out);

struct ParserStats {
  std::uint64_t frames = 0;         ///< frames with a valid checksum
  std::uint64_t bad_checksum = 0;   ///< candidate frames whose checksum failed
  std::uint64_t unknown_msgid = 0;  ///< candidate frames with an id we cannot check
  std::uint64_t bad_incompat = 0;   ///< candidate frames with unknown incompat flags
  std::uint64_t skipped_bytes = 0;  ///< bytes discarded while resynchronising
};

/// Stream parser: accepts bytes in arbitrary pieces (partial frames, several
/// frames per datagram, garbage between them) and yields every frame whose
/// checksum is valid. On a failed candidate it drops only the magic byte and
/// searches again, so a frame hidden right behind garbage is still found.
class FrameParser {
 public:
  explicit FrameParser(CrcExtraLookup lookup);

  /// Copies as many bytes as fit into the internal buffer; returns how many.
  std::size_t Append(std::span<const std::uint8_t> bytes);
  /// Extracts the next valid frame from the buffered bytes.
  bool Poll(FrameView& frame);
  /// Appends and polls until `bytes` are consumed, calling on_frame(FrameView) per frame.
  template <class OnFrame>
  void Parse(std::span<const std::uint8_t> bytes, OnFrame&& on_frame) {
    FrameView f;
    while (!bytes.empty()) {
      bytes = bytes.subspan(Append(bytes));
      while (Poll(f)) on_frame(f);
    }
  }
  void Reset();
  const ParserStats& stats() const { return stats_; }

 private:
  static constexpr std::size_t kCapacity = 2 * kMaxFrameLen;
  void Drop(std::size_t n) { head_ += n; }

  CrcExtraLookup lookup_;
  std::array<std::uint8_t, kCapacity> buf_{};
  std::size_t head_ = 0, tail_ = 0;
  ParserStats stats_;
};

}  // namespace ugv::mavlink
