// Fuzz target: the MAVLink stream parser and the message decoders on
// arbitrary bytes, fed in pieces whose sizes come from the input itself.

#include <cstddef>
#include <cstdint>
#include <span>

#include "ugv/mavlink/link.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ugv::mavlink;
  if (size == 0) return 0;
  Link link({});
  std::size_t pos = 1;
  const std::size_t piece = 1 + data[0] % 64;
  while (pos < size) {
    const std::size_t n = std::min(piece, size - pos);
    link.Receive(std::span(data + pos, n), 0, [](const FrameView& f, const Message& m) {
      // Re-encode what was decoded: the encoder must accept every decoded message.
      std::array<std::uint8_t, kMaxPayloadLen> buf{};
      const EncodedPayload e = EncodePayload(m, buf);
      if (e.msgid != f.msgid || e.length > kMaxPayloadLen) __builtin_trap();
    });
    pos += n;
  }
  return 0;
}
