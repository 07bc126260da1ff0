#include "ugv/mavlink/signing.h"

#include <algorithm>
#include <cstring>

#include "ugv/core/error.h"

namespace ugv::mavlink {

namespace {
int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}
bool IsSpace(char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t'; }
}  // namespace

std::optional<SecretKey> ParseHexKey(std::string_view text) {
  while (!text.empty() && IsSpace(text.front())) text.remove_prefix(1);
  while (!text.empty() && IsSpace(text.back())) text.remove_suffix(1);
  if (text.size() != 64) return std::nullopt;
  SecretKey key{};
  for (std::size_t i = 0; i < 32; ++i) {
    const int hi = HexValue(text[2 * i]), lo = HexValue(text[2 * i + 1]);
    if (hi < 0 || lo < 0) return std::nullopt;
    key[i] = static_cast<std::uint8_t>(hi * 16 + lo);
  }
  return key;
}

void Sha256::Signature48(const SecretKey& key, const std::uint8_t* data, std::size_t len,
                         std::uint8_t out[6]) {
  std::uint8_t digest[Sha256Digest::kDigestLen];
  digest_.Reset();
  digest_.Update(key.data(), key.size());
  digest_.Update(data, len);
  digest_.Final(digest);
  std::memcpy(out, digest, 6);
}

std::uint64_t SignatureTimestamp(const std::uint8_t* block) {
  std::uint64_t ts = 0;
  for (int i = 5; i >= 0; --i) ts = (ts << 8) | block[1 + i];
  return ts;
}

std::uint64_t FrameSigner::Sign(std::span<std::uint8_t> frame, std::uint64_t now_ts) {
  UGV_DEMAND(frame.size() >= kHeaderLen + kChecksumLen + kSignatureLen);
  UGV_DEMAND((frame[2] & kIncompatSigned) != 0);
  const std::uint64_t ts = std::max(now_ts, last_ts_ + 1) & 0xFFFFFFFFFFFFull;
  last_ts_ = ts;
  std::uint8_t* block = frame.data() + frame.size() - kSignatureLen;
  block[0] = link_id_;
  for (int i = 0; i < 6; ++i) block[1 + i] = static_cast<std::uint8_t>(ts >> (8 * i));
  sha_.Signature48(key_, frame.data(), frame.size() - 6, block + 7);
  return ts;
}

std::string_view ToString(VerifyResult r) {
  switch (r) {
    case VerifyResult::kAccepted:
      return "accepted";
    case VerifyResult::kUnsigned:
      return "unsigned";
    case VerifyResult::kBadSignature:
      return "bad signature";
    case VerifyResult::kReplayed:
      return "replayed timestamp";
    case VerifyResult::kStale:
      return "stale timestamp";
  }
  return "?";
}

VerifyResult SignatureVerifier::Verify(const FrameView& f, std::uint64_t local_now_ts) {
  if (!f.is_signed()) return VerifyResult::kUnsigned;
  const std::uint8_t* block = f.signature_block();
  std::uint8_t expected[6];
  sha_.Signature48(key_, f.raw, f.raw_len - 6, expected);
  // Constant-time comparison: do not leak how many bytes matched.
  std::uint8_t diff = 0;
  for (int i = 0; i < 6; ++i) diff = static_cast<std::uint8_t>(diff | (expected[i] ^ block[7 + i]));
  if (diff != 0) return VerifyResult::kBadSignature;

  const std::uint8_t link_id = block[0];
  const std::uint64_t ts = SignatureTimestamp(block);
  local_ts_ = std::max(local_ts_, local_now_ts);
  Stream* stream = nullptr;
  for (std::size_t i = 0; i < n_streams_; ++i) {
    Stream& s = streams_[i];
    if (s.sysid == f.sysid && s.compid == f.compid && s.link_id == link_id) stream = &s;
  }
  if (stream != nullptr) {
    if (ts <= stream->last_ts) return VerifyResult::kReplayed;
  } else {
    if (ts + kNewStreamWindow < local_ts_) return VerifyResult::kStale;
    if (n_streams_ < kMaxStreams) {
      stream = &streams_[n_streams_++];
    } else {
      // Table full: reuse the least recently active stream.
      stream = &*std::min_element(
          streams_.begin(), streams_.end(),
          [](const Stream& a, const Stream& b) { return a.last_ts < b.last_ts; });
    }
    stream->sysid = f.sysid;
    stream->compid = f.compid;
    stream->link_id = link_id;
  }
  stream->last_ts = ts;
  local_ts_ = std::max(local_ts_, ts);
  return VerifyResult::kAccepted;
}

}  // namespace ugv::mavlink
