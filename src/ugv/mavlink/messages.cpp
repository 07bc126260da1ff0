#include "ugv/mavlink/messages.h"

#include <algorithm>
#include <cstring>

namespace ugv::mavlink {

Statustext Statustext::Make(std::uint8_t sev, std::string_view s) {
  Statustext m;
  m.severity = sev;
  const std::size_t n = std::min(s.size(), m.text.size());
  std::memcpy(m.text.data(), s.data(), n);
  return m;
}
std::string_view Statustext::view() const {
  const void* nul = std::memchr(text.data(), 0, text.size());
  const std::size_t n =
      nul ? static_cast<std::size_t>(static_cast<const char*>(nul) - text.data()) : text.size();
  return {text.data(), n};
}
bool Statustext::has_terminator() const {
  return std::memchr(text.data(), 0, text.size()) != nullptr;
}

std::size_t SplitStatustext(std::uint8_t severity, std::string_view text, std::uint16_t id,
                            std::span<Statustext> out) {
  constexpr std::size_t kChunk = kStatustextChunkChars;
  if (out.empty()) return 0;
  if (text.size() <= kChunk || out.size() == 1 || id == 0) {
    out[0] = Statustext::Make(severity, text);
    if (text.size() > kChunk) std::memcpy(out[0].text.data() + kChunk - 3, "...", 3);
    return 1;
  }
  // chunk_seq is a uint8_t: at most 256 chunks.
  const std::size_t max_chunks = std::min<std::size_t>(out.size(), 256);
  // n characters take n / 50 + 1 chunks: the last one always has room for the NUL.
  const std::size_t max_chars = max_chunks * kChunk - 1;
  const bool cut = text.size() > max_chars;
  const std::size_t n = cut ? max_chars : text.size();
  const std::size_t chunks = n / kChunk + 1;
  for (std::size_t c = 0; c < chunks; ++c) {
    Statustext& m = out[c];
    m = Statustext{};
    m.severity = severity;
    m.id = id;
    m.chunk_seq = static_cast<std::uint8_t>(c);
    const std::size_t begin = c * kChunk;
    const std::size_t len = std::min(kChunk, n - begin);
    std::memcpy(m.text.data(), text.data() + begin, len);
  }
  if (cut) {
    // The last chunk holds 49 characters and the NUL: its last three become "...".
    Statustext& last = out[chunks - 1];
    std::memcpy(last.text.data() + kChunk - 4, "...", 3);
  }
  return chunks;
}

std::vector<StatustextAssembler::Text> StatustextAssembler::Add(std::uint8_t sysid,
                                                                std::uint8_t compid,
                                                                const Statustext& m) {
  std::vector<Text> done;
  if (m.id == 0) {
    done.push_back({m.severity, std::string(m.view())});
    return done;
  }
  auto it = std::find_if(pending_.begin(), pending_.end(), [&](const Pending& p) {
    return p.sysid == sysid && p.compid == compid && p.id == m.id;
  });
  if (it != pending_.end() && m.chunk_seq < it->next_seq) {
    // A chunk already taken again: a duplicate, unless a different chunk 0 starts
    // a new text under the same id (then the old one lost its end).
    if (m.chunk_seq != 0 || std::string_view(it->text).substr(0, m.view().size()) == m.view())
      return done;
    done.push_back({it->severity, it->text + "..."});
    pending_.erase(it);
    it = pending_.end();
  }
  if (it == pending_.end()) {
    if (pending_.size() >= kMaxPending) {
      auto oldest = std::min_element(
          pending_.begin(), pending_.end(),
          [](const Pending& a, const Pending& b) { return a.started < b.started; });
      done.push_back({oldest->severity, oldest->text + "..."});
      pending_.erase(oldest);
    }
    Pending p;
    p.sysid = sysid;
    p.compid = compid;
    p.id = m.id;
    p.severity = m.severity;
    p.started = arrivals_++;
    pending_.push_back(std::move(p));
    it = pending_.end() - 1;
  }
  if (m.chunk_seq > it->next_seq) it->text += "...";  // chunks lost in between
  it->text += m.view();
  it->next_seq = static_cast<unsigned>(m.chunk_seq) + 1;
  if (m.has_terminator() || it->next_seq > 255) {
    done.push_back({it->severity, std::move(it->text)});
    pending_.erase(it);
  }
  return done;
}

bool KnownCrcExtra(std::uint32_t msgid, std::uint8_t* crc_extra) {
  return VisitMessageId(msgid, [&]<class M>(std::type_identity<M>) { *crc_extra = M::kCrcExtra; });
}

std::string_view MessageName(std::uint32_t msgid) {
  std::string_view name = "UNKNOWN";
  VisitMessageId(msgid, [&]<class M>(std::type_identity<M>) { name = M::kName; });
  return name;
}

std::optional<Message> DecodeMessage(const FrameView& frame) {
  std::optional<Message> out;
  VisitMessageId(frame.msgid, [&]<class M>(std::type_identity<M>) {
    // Decoded in place: the variant is as large as the largest message.
    Message& m = out.emplace(std::in_place_type<M>);
    DecodeFields(frame.payload, frame.payload_len, std::get<M>(m));
  });
  return out;
}

EncodedPayload EncodePayload(const Message& m, std::span<std::uint8_t, kMaxPayloadLen> buf) {
  return VisitMessage(m, [&](const auto& msg) { return EncodePayload(msg, buf); });
}

}  // namespace ugv::mavlink
