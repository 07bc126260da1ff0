#include "ugv/mavlink/frame.h"

#include <cstring>

#include "ugv/core/error.h"
#include "ugv/mavlink/codec.h"
#include "ugv/mavlink/crc.h"

namespace ugv::mavlink {

std::size_t SerializeFrame(const FrameHeader& header, std::uint32_t msgid,
                           std::span<const std::uint8_t> payload, std::uint8_t crc_extra,
                           bool reserve_signature, std::span<std::uint8_t, kMaxFrameLen> out) {
  UGV_DEMAND(payload.size() <= kMaxPayloadLen);
  if (!payload.empty()) std::memmove(out.data() + kHeaderLen, payload.data(), payload.size());
  return FinishFrame(header, msgid, payload.size(), crc_extra, reserve_signature, out);
}

std::size_t FinishFrame(const FrameHeader& header, std::uint32_t msgid, std::size_t payload_len,
                        std::uint8_t crc_extra, bool reserve_signature,
                        std::span<std::uint8_t, kMaxFrameLen> out) {
  UGV_DEMAND(payload_len <= kMaxPayloadLen);
  std::uint8_t* p = out.data();
  // Trailing-zero truncation; the first payload byte is always sent.
  const std::size_t len = payload_len == 0 ? 0 : TruncatedLength(p + kHeaderLen, payload_len);
  p[0] = kMagicV2;
  p[1] = static_cast<std::uint8_t>(len);
  p[2] = reserve_signature ? kIncompatSigned : 0;
  p[3] = header.compat_flags;
  p[4] = header.seq;
  p[5] = header.sysid;
  p[6] = header.compid;
  p[7] = static_cast<std::uint8_t>(msgid & 0xFF);
  p[8] = static_cast<std::uint8_t>((msgid >> 8) & 0xFF);
  p[9] = static_cast<std::uint8_t>((msgid >> 16) & 0xFF);
  std::uint16_t crc = CrcAccumulate(p + 1, kHeaderLen - 1 + len, kCrcInit);
  crc = CrcAccumulate(crc_extra, crc);
  p[kHeaderLen + len] = static_cast<std::uint8_t>(crc & 0xFF);
  p[kHeaderLen + len + 1] = static_cast<std::uint8_t>(crc >> 8);
  std::size_t total = kHeaderLen + len + kChecksumLen;
  if (reserve_signature) {
    std::memset(p + total, 0, kSignatureLen);
    total += kSignatureLen;
  }
  return total;
}

FrameParser::FrameParser(CrcExtraLookup lookup) : lookup_(lookup) { UGV_DEMAND(lookup != nullptr); }

void FrameParser::Reset() {
  head_ = tail_ = 0;
  stats_ = {};
}

std::size_t FrameParser::Append(std::span<const std::uint8_t> bytes) {
  if (head_ > 0 && (tail_ + bytes.size() > kCapacity || head_ == tail_)) {
    std::memmove(buf_.data(), buf_.data() + head_, tail_ - head_);
    tail_ -= head_;
    head_ = 0;
  }
  const std::size_t n = std::min(bytes.size(), kCapacity - tail_);
  std::memcpy(buf_.data() + tail_, bytes.data(), n);
  tail_ += n;
  return n;
}

bool FrameParser::Poll(FrameView& f) {
  for (;;) {
    // Resynchronise on the next magic byte.
    const std::uint8_t* start = buf_.data() + head_;
    const std::size_t avail = tail_ - head_;
    if (avail == 0) return false;
    if (start[0] != kMagicV2) {
      const void* m = std::memchr(start, kMagicV2, avail);
      const std::size_t skip =
          m ? static_cast<std::size_t>(static_cast<const std::uint8_t*>(m) - start) : avail;
      stats_.skipped_bytes += skip;
      Drop(skip);
      continue;
    }
    if (avail < kHeaderLen) return false;
    const std::uint8_t incompat = start[2];
    if ((incompat & ~kKnownIncompatFlags) != 0) {
      ++stats_.bad_incompat;
      ++stats_.skipped_bytes;
      Drop(1);
      continue;
    }
    const std::uint8_t len = start[1];
    const std::size_t total =
        kHeaderLen + len + kChecksumLen + ((incompat & kIncompatSigned) ? kSignatureLen : 0);
    const std::uint32_t msgid = static_cast<std::uint32_t>(start[7]) |
                                (static_cast<std::uint32_t>(start[8]) << 8) |
                                (static_cast<std::uint32_t>(start[9]) << 16);
    std::uint8_t crc_extra = 0;
    if (!lookup_(msgid, &crc_extra)) {
      // Without CRC_EXTRA the frame cannot be validated; treat the magic as garbage.
      ++stats_.unknown_msgid;
      ++stats_.skipped_bytes;
      Drop(1);
      continue;
    }
    if (avail < total) {
      // Wait for the rest; the buffer always has room for a maximal frame.
      if (head_ + total > kCapacity) {
        std::memmove(buf_.data(), start, avail);
        head_ = 0;
        tail_ = avail;
      }
      return false;
    }
    std::uint16_t crc = CrcAccumulate(start + 1, kHeaderLen - 1 + len, kCrcInit);
    crc = CrcAccumulate(crc_extra, crc);
    const std::uint16_t wire =
        static_cast<std::uint16_t>(start[kHeaderLen + len] | (start[kHeaderLen + len + 1] << 8));
    if (crc != wire) {
      ++stats_.bad_checksum;
      ++stats_.skipped_bytes;
      Drop(1);
      continue;
    }
    f.seq = start[4];
    f.sysid = start[5];
    f.compid = start[6];
    f.incompat_flags = incompat;
    f.compat_flags = start[3];
    f.msgid = msgid;
    f.payload = start + kHeaderLen;
    f.payload_len = len;
    f.raw = start;
    f.raw_len = total;
    ++stats_.frames;
    Drop(total);
    return true;
  }
}

}  // namespace ugv::mavlink
