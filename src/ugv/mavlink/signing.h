#pragma once
// MAVLink v2 message signing (https://mavlink.io/en/guide/message_signing.html).
//
// Signature block (13 bytes after the checksum): link id (1), timestamp (6,
// little endian, units of 10 µs since 2015-01-01 00:00:00 UTC), signature (6):
//   signature = first 48 bits of SHA-256(secret_key[32] + header + payload +
//                                        checksum + link_id + timestamp)
// The signed incompat flag is part of the header, so it must be set before
// the checksum and the signature are computed (SerializeFrame does that).
//
// Sender: the timestamp of every frame is max(now, previous + 1), strictly
// increasing per link even at more than 100 000 frames/s.
// Receiver, per stream (sysid, compid, link id):
//   - the signature must match (else kBadSignature);
//   - a known stream must carry a timestamp greater than its last one (else
//     kReplayed);
//   - a new stream must not be older than the local timestamp minus one minute
//     (else kStale); the local timestamp is max(own clock, newest accepted).
// What to do with unsigned frames is the caller's policy (see link.h).
//
// SHA-256 is the project's own (sha256.h): no library, so the same code signs on
// the microcontroller.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "ugv/mavlink/frame.h"
#include "ugv/mavlink/sha256.h"

namespace ugv::mavlink {

using SecretKey = std::array<std::uint8_t, 32>;

/// Parses a key written as 64 hexadecimal characters (surrounding whitespace
/// allowed); nullopt when malformed.
std::optional<SecretKey> ParseHexKey(std::string_view text);

/// Seconds from the UNIX epoch to 2015-01-01 00:00:00 UTC.
inline constexpr std::uint64_t kSigningEpochUnixS = 1420070400;
/// One minute in signing units (10 µs): the window for a new stream.
inline constexpr std::uint64_t kNewStreamWindow = 6'000'000;
/// UNIX time [µs] to signing time [10 µs since 2015-01-01].
constexpr std::uint64_t SigningTimestampFromUnixUs(std::uint64_t unix_us) {
  const std::uint64_t epoch_us = kSigningEpochUnixS * 1'000'000;
  return unix_us > epoch_us ? (unix_us - epoch_us) / 10 : 0;
}

/// The MAVLink signature hash (one per thread that signs or verifies).
class Sha256 {
 public:
  /// The first 6 bytes of SHA-256(key + data).
  void Signature48(const SecretKey& key, const std::uint8_t* data, std::size_t len,
                   std::uint8_t out[6]);

 private:
  Sha256Digest digest_;
};

class FrameSigner {
 public:
  FrameSigner(const SecretKey& key, std::uint8_t link_id) : key_(key), link_id_(link_id) {}
  /// Fills the last 13 bytes of `frame` (serialised with reserve_signature) and
  /// returns the timestamp used: max(now_ts, previous + 1).
  std::uint64_t Sign(std::span<std::uint8_t> frame, std::uint64_t now_ts);
  std::uint64_t last_timestamp() const { return last_ts_; }

 private:
  SecretKey key_;
  std::uint8_t link_id_;
  std::uint64_t last_ts_ = 0;
  Sha256 sha_;
};

enum class VerifyResult { kAccepted, kUnsigned, kBadSignature, kReplayed, kStale };
std::string_view ToString(VerifyResult r);

class SignatureVerifier {
 public:
  explicit SignatureVerifier(const SecretKey& key) : key_(key) {}
  /// Checks a received frame; updates the stream table only when accepted.
  VerifyResult Verify(const FrameView& frame, std::uint64_t local_now_ts);
  std::uint64_t local_timestamp() const { return local_ts_; }

 private:
  struct Stream {
    std::uint8_t sysid = 0, compid = 0, link_id = 0;
    std::uint64_t last_ts = 0;
  };
  static constexpr std::size_t kMaxStreams = 16;
  SecretKey key_;
  std::array<Stream, kMaxStreams> streams_{};
  std::size_t n_streams_ = 0;
  std::uint64_t local_ts_ = 0;
  Sha256 sha_;
};

/// Reads the 48-bit little-endian timestamp of a signature block.
std::uint64_t SignatureTimestamp(const std::uint8_t* block);

}  // namespace ugv::mavlink
