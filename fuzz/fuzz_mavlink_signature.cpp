// Fuzz target: the signature check and replay/stale logic on arbitrary
// frames (with valid checksums, so the verifier is reached), under a
// signing-required policy. Nothing forged may ever be accepted.

#include <cstddef>
#include <cstdint>
#include <span>

#include "ugv/mavlink/link.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ugv::mavlink;
  if (size < 2) return 0;
  SecretKey key{};
  key.fill(0x5A);
  LinkConfig cfg;
  cfg.key = key;
  cfg.require_signing = true;
  Link rx(cfg);
  // Build frames from the input: each chunk becomes a payload of a known
  // message id with a correct checksum and the signed flag set; the signature
  // block comes from the input too.
  std::size_t pos = 0;
  std::uint64_t local_ts = 1000;
  while (pos + 2 <= size) {
    const std::size_t len = std::min<std::size_t>(data[pos] % 64, size - pos - 1);
    const std::uint8_t selector = data[pos + 1];
    pos += 2;
    const std::uint32_t ids[] = {Heartbeat::kId, CommandLong::kId, ManualControl::kId,
                                 SetActuatorControlTarget::kId};
    const std::uint32_t id = ids[selector % 4];
    std::uint8_t extra = 0;
    KnownCrcExtra(id, &extra);
    std::array<std::uint8_t, kMaxFrameLen> frame{};
    const std::size_t plen = std::min(len, size - pos);
    FrameHeader h;
    h.sysid = selector;
    const std::size_t n = SerializeFrame(h, id, std::span(data + pos, plen), extra, true, frame);
    pos += plen;
    for (std::size_t i = 0; i < kSignatureLen && pos < size; ++i)
      frame[n - kSignatureLen + i] = data[pos++];
    local_ts += selector;
    rx.Receive(std::span(frame.data(), n), local_ts, [](const FrameView&, const Message&) {
      // A random 48-bit signature matching is a 2^-48 event: treat it as a bug.
      __builtin_trap();
    });
  }
  return 0;
}
