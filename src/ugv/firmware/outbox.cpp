#include "ugv/firmware/outbox.h"

#include <mutex>

namespace ugv::firmware {

namespace mav = ugv::mavlink;

void Outbox::Push(const mav::Message& m) {
  {
    std::lock_guard lock(mutex_);
    PushLocked(m);
  }
  signal_.Notify();
}

void Outbox::Status(std::uint8_t severity, std::string_view text) {
  std::array<mav::Statustext, kMaxStatusChunks> chunks;
  std::uint16_t id = 0;
  if (text.size() > mav::kStatustextChunkChars) {
    // A new non-zero id per chunked text (0 means "not chunked").
    do {
      id = static_cast<std::uint16_t>(status_id_.fetch_add(1) + 1);
    } while (id == 0);
  }
  const std::size_t n = mav::SplitStatustext(severity, text, id, chunks);
  {
    // One lock for all chunks: texts from different threads do not interleave.
    std::lock_guard lock(mutex_);
    for (std::size_t i = 0; i < n; ++i) PushLocked(chunks[i]);
  }
  signal_.Notify();
}

bool Outbox::Pop(mav::Message& out) {
  std::lock_guard lock(mutex_);
  if (count_ == 0) return false;
  out = ring_[head_];
  head_ = (head_ + 1) % kOutboxCapacity;
  --count_;
  return true;
}

void Outbox::PushLocked(const mav::Message& m) {
  // Full (a flood of commands): drop the oldest, the newest answer matters most.
  if (count_ == kOutboxCapacity) {
    head_ = (head_ + 1) % kOutboxCapacity;
    --count_;
  }
  ring_[(head_ + count_) % kOutboxCapacity] = m;
  ++count_;
}

}  // namespace ugv::firmware
