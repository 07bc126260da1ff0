// The project's SHA-256 against OpenSSL's: digests of every length across the
// block and padding boundaries, split updates, and the MAVLink signature of
// signed frames recomputed with OpenSSL.

#include "ugv/mavlink/sha256.h"

#include <gtest/gtest.h>
#include <openssl/evp.h>

#include <array>
#include <cstring>
#include <vector>

#include "ugv/core/rng.h"
#include "ugv/mavlink/link.h"
#include "ugv/mavlink/signing.h"

namespace ugv::mavlink {
namespace {

std::array<std::uint8_t, 32> OpenSslSha256(const std::vector<std::uint8_t>& data) {
  std::array<std::uint8_t, 32> out{};
  unsigned int len = 0;
  EXPECT_EQ(EVP_Digest(data.data(), data.size(), out.data(), &len, EVP_sha256(), nullptr), 1);
  EXPECT_EQ(len, 32u);
  return out;
}

std::array<std::uint8_t, 32> OwnSha256(const std::vector<std::uint8_t>& data, std::size_t split) {
  Sha256Digest d;
  d.Update(data.data(), split);
  d.Update(data.data() + split, data.size() - split);
  std::array<std::uint8_t, 32> out{};
  d.Final(out.data());
  return out;
}

TEST(Sha256, FipsExampleAbc) {
  // FIPS 180-4 example (NIST CSRC "SHA256.pdf"): SHA-256("abc").
  const std::vector<std::uint8_t> abc = {'a', 'b', 'c'};
  const std::array<std::uint8_t, 32> expected = {0xba, 0x78, 0x16, 0xbf, 0x8f, 0x01, 0xcf, 0xea,
                                                 0x41, 0x41, 0x40, 0xde, 0x5d, 0xae, 0x22, 0x23,
                                                 0xb0, 0x03, 0x61, 0xa3, 0x96, 0x17, 0x7a, 0x9c,
                                                 0xb4, 0x10, 0xff, 0x61, 0xf2, 0x00, 0x15, 0xad};
  EXPECT_EQ(OwnSha256(abc, 1), expected);
}

TEST(Sha256, EveryLengthUpTo300BytesMatchesOpenSsl) {
  Rng rng(7);
  for (std::size_t n = 0; n <= 300; ++n) {
    std::vector<std::uint8_t> data(n);
    for (auto& b : data) b = static_cast<std::uint8_t>(rng.Next());
    const auto expected = OpenSslSha256(data);
    // Whole, and split at a pseudo-random point (the buffered path).
    EXPECT_EQ(OwnSha256(data, 0), expected) << "length " << n;
    EXPECT_EQ(OwnSha256(data, n == 0 ? 0 : rng.Next() % (n + 1)), expected) << "length " << n;
  }
}

TEST(Sha256, MavlinkSignatureMatchesOpenSslOverKeyAndFrame) {
  SecretKey key{};
  for (std::size_t i = 0; i < key.size(); ++i) key[i] = static_cast<std::uint8_t>(3 * i + 1);
  LinkConfig cfg;
  cfg.key = key;
  cfg.link_id = 5;
  Link link(cfg);
  CommandLong c;
  c.command = 400;
  c.param[0] = 1.0f;
  c.target_system = 1;
  for (std::uint64_t ts : {1ull, 123456789ull, 0xFFFFFFFFFFull}) {
    std::array<std::uint8_t, kMaxFrameLen> buf{};
    const std::size_t n = link.Pack(Message{c}, ts, buf);
    ASSERT_GT(n, kSignatureLen);
    // signature = first 48 bits of SHA-256(key + frame up to the signature bytes).
    std::vector<std::uint8_t> hashed(key.begin(), key.end());
    hashed.insert(hashed.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n - 6));
    const auto digest = OpenSslSha256(hashed);
    EXPECT_EQ(std::memcmp(digest.data(), buf.data() + n - 6, 6), 0) << "timestamp " << ts;
  }
}

}  // namespace
}  // namespace ugv::mavlink
