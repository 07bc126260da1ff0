#include "ugv/mavlink/link.h"

#include "ugv/core/error.h"

namespace ugv::mavlink {

Link::Link(const LinkConfig& config) : config_(config), parser_(&KnownCrcExtra) {
  if (config.require_signing && !config.key) {
    RaiseInputError("MAVLink link: require_signing needs a signing key");
  }
  if (config.key) {
    signer_.emplace(*config.key, config.link_id);
    verifier_.emplace(*config.key);
  }
}

std::size_t Link::Pack(const Message& message, std::uint64_t now_ts,
                       std::span<std::uint8_t, kMaxFrameLen> out) {
  // The payload is encoded where the frame carries it: no intermediate buffer
  // to clear and copy.
  const EncodedPayload e = EncodePayload(message, out.subspan<kHeaderLen, kMaxPayloadLen>());
  return Finish(e, now_ts, out);
}

std::size_t Link::Finish(const EncodedPayload& e, std::uint64_t now_ts,
                         std::span<std::uint8_t, kMaxFrameLen> out) {
  FrameHeader h;
  h.seq = seq_++;
  h.sysid = config_.sysid;
  h.compid = config_.compid;
  const std::size_t n = FinishFrame(h, e.msgid, e.length, e.crc_extra, signer_.has_value(), out);
  if (signer_) signer_->Sign(out.first(n), now_ts);
  return n;
}

bool Link::Admit(const FrameView& f, std::uint64_t now_ts) {
  if (!verifier_) return true;
  switch (verifier_->Verify(f, now_ts)) {
    case VerifyResult::kAccepted:
      return true;
    case VerifyResult::kUnsigned:
      if (!config_.require_signing) return true;
      ++stats_.dropped_unsigned;
      return false;
    case VerifyResult::kBadSignature:
      ++stats_.dropped_bad_signature;
      return false;
    case VerifyResult::kReplayed:
      ++stats_.dropped_replayed;
      return false;
    case VerifyResult::kStale:
      ++stats_.dropped_stale;
      return false;
  }
  return false;
}

}  // namespace ugv::mavlink
