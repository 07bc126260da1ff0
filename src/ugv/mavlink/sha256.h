#pragma once
// SHA-256 (FIPS 180-4, https://doi.org/10.6028/NIST.FIPS.180-4) without any
// library or OS dependency, for MAVLink signing on the host and on the
// microcontroller alike. No heap, no exceptions; the state is 108 bytes.
//
// Per 64-byte block M (16 big-endian words W_0..W_15), with
//   W_t = s1(W_{t-2}) + W_{t-7} + s0(W_{t-15}) + W_{t-16}        (t = 16..63)
//   s0(x) = ROTR7 ^ ROTR18 ^ SHR3,   s1(x) = ROTR17 ^ ROTR19 ^ SHR10
// and 64 rounds over the working variables a..h:
//   T1 = h + S1(e) + Ch(e,f,g) + K_t + W_t,   T2 = S0(a) + Maj(a,b,c)
//   S0(a) = ROTR2 ^ ROTR13 ^ ROTR22,   S1(e) = ROTR6 ^ ROTR11 ^ ROTR25
//   Ch = (e & f) ^ (~e & g),   Maj = (a & b) ^ (a & c) ^ (b & c)
//   h=g g=f f=e e=d+T1 d=c c=b b=a a=T1+T2, then H_i += a..h.
// Padding: 0x80, zeros, the message length in bits as 64-bit big endian.
// Checked against OpenSSL's digests in tests/mavlink/sha256_test.cpp.

#include <array>
#include <cstddef>
#include <cstdint>

namespace ugv::mavlink {

class Sha256Digest {
 public:
  static constexpr std::size_t kDigestLen = 32;
  Sha256Digest() { Reset(); }
  void Reset();
  void Update(const std::uint8_t* data, std::size_t len);
  /// Writes the 32-byte digest; the object must be Reset before reuse.
  void Final(std::uint8_t out[kDigestLen]);

 private:
  void Block(const std::uint8_t* block);
  std::array<std::uint32_t, 8> h_{};
  std::array<std::uint8_t, 64> buf_{};
  std::size_t buf_len_ = 0;
  std::uint64_t total_len_ = 0;
};

}  // namespace ugv::mavlink
