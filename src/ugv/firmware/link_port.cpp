#include "ugv/firmware/link_port.h"

namespace ugv::firmware {

void LinkPort::Send(const mavlink::Message& m) {
  std::array<std::uint8_t, mavlink::kMaxFrameLen> buf{};
  const std::size_t n = link_.Pack(m, mavlink::SigningTimestampFromUnixUs(clock_.UnixUs()), buf);
  socket_.Send(std::span<const std::uint8_t>(buf.data(), n));
}

}  // namespace ugv::firmware
