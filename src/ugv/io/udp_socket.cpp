#include "ugv/io/udp_socket.h"

#include <arpa/inet.h>
#include <fmt/format.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>

#include "ugv/core/error.h"

namespace ugv::io {
namespace {

sockaddr_in ToSockaddr(const SocketAddress& a) {
  sockaddr_in s{};
  s.sin_family = AF_INET;
  s.sin_port = htons(static_cast<std::uint16_t>(a.port));
  inet_pton(AF_INET, a.host.c_str(), &s.sin_addr);
  return s;
}

}  // namespace

std::string SocketAddress::ToString() const { return fmt::format("{}:{}", host, port); }

SocketAddress ParseSocketAddress(const std::string& text, const std::string& what) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0) {
    throw InputError(fmt::format("{}: '{}' is not HOST:PORT", what, text));
  }
  SocketAddress a;
  a.host = text.substr(0, colon);
  if (a.host == "localhost") a.host = "127.0.0.1";
  in_addr tmp{};
  if (inet_pton(AF_INET, a.host.c_str(), &tmp) != 1) {
    throw InputError(fmt::format("{}: '{}' is not an IPv4 address", what, a.host));
  }
  const std::string port = text.substr(colon + 1);
  const bool digits =
      !port.empty() && port.size() <= 5 &&
      std::all_of(port.begin(), port.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
  if (!digits || std::stoi(port) > 65535) {
    throw InputError(fmt::format("{}: port '{}' is not a number in 0..65535", what, port));
  }
  a.port = std::stoi(port);
  return a;
}

UdpSocket::UdpSocket(const SocketAddress& local, const SocketAddress& remote,
                     const std::string& local_what) {
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw InputError(fmt::format("UDP socket: {}", std::strerror(errno)));
  const sockaddr_in l = ToSockaddr(local);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&l), sizeof(l)) != 0) {
    const int e = errno;
    ::close(fd_);
    throw InputError(
        fmt::format("{} {}: cannot bind: {}", local_what, local.ToString(), std::strerror(e)));
  }
  sockaddr_in bound{};
  socklen_t len = sizeof(bound);
  getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &len);
  local_port_ = ntohs(bound.sin_port);
  const int rcvbuf = 1 << 20;
  setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof(rcvbuf));
  const sockaddr_in r = ToSockaddr(remote);
  static_assert(sizeof(r) <= sizeof(remote_));
  std::memcpy(remote_.data(), &r, sizeof(r));
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpSocket::Send(std::span<const std::uint8_t> d) {
  return ::sendto(fd_, d.data(), d.size(), MSG_DONTWAIT,
                  reinterpret_cast<const sockaddr*>(remote_.data()),
                  sizeof(sockaddr_in)) == static_cast<ssize_t>(d.size());
}

long UdpSocket::Receive(std::span<std::uint8_t> buffer, int timeout_ms) {
  pollfd p{fd_, POLLIN, 0};
  const int r = ::poll(&p, 1, timeout_ms);
  if (r <= 0) return r == 0 ? 0 : (errno == EINTR ? 0 : -1);
  const ssize_t n = ::recv(fd_, buffer.data(), buffer.size(), MSG_DONTWAIT);
  // ECONNREFUSED: an ICMP "port unreachable" from an earlier send; not an error of this socket.
  if (n < 0) return (errno == EAGAIN || errno == EINTR || errno == ECONNREFUSED) ? 0 : -1;
  return static_cast<long>(n);
}

int FreeUdpPort() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw InputError("cannot create a UDP socket to find a free port");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof a;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    ::close(fd);
    throw InputError("cannot find a free UDP port on 127.0.0.1");
  }
  ::close(fd);
  return ntohs(a.sin_port);
}

}  // namespace ugv::io
