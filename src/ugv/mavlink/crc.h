#pragma once
// MAVLink checksum: CRC-16/MCRF4XX (the "X.25" CRC of the MAVLink docs):
// polynomial 0x1021 reflected (0x8408), initial value 0xFFFF, no final XOR.
// The frame checksum covers the header after the magic byte and the payload,
// then one CRC_EXTRA byte per message id that folds the message's field
// layout into the checksum, so that two ends disagreeing about a message's
// definition reject each other's frames instead of misreading them.
//
// CRC_EXTRA (mavgen's algorithm): accumulate "NAME " and, for each field of
// the base (non-extension) part in wire order, "type name " and, for an array,
// one byte with its length; then extra = (crc & 0xFF) ^ (crc >> 8).
// Everything here is constexpr so each message's CRC_EXTRA is computed from
// its field description (codec.h) at compile time and checked against
// common.xml's value.
//
// At run time buffers are checksummed eight bytes per step ("slicing by 8":
// eight 256-entry tables, 4 KiB of constants) instead of bit by bit: the
// checksum is most of the cost of packing and of parsing a frame
// (docs/benchmarks.md). The bitwise form stays as the reference for constant
// evaluation and for single bytes; tests/mavlink checks both agree.

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <span>
#include <string_view>
#include <type_traits>

namespace ugv::mavlink {

inline constexpr std::uint16_t kCrcInit = 0xFFFF;

/// One step of CRC-16/MCRF4XX (the MAVLink "crc_accumulate").
constexpr std::uint16_t CrcAccumulate(std::uint8_t byte, std::uint16_t crc) {
  std::uint8_t tmp = static_cast<std::uint8_t>(byte ^ static_cast<std::uint8_t>(crc & 0xFF));
  tmp = static_cast<std::uint8_t>(tmp ^ static_cast<std::uint8_t>(tmp << 4));
  return static_cast<std::uint16_t>((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4));
}

namespace detail {

/// kCrcSlices[k][b]: the checksum change of byte b followed by k zero bytes
/// (slice 0 is the classic byte table). The CRC is linear, so eight bytes are
/// the XOR of eight lookups that do not depend on each other.
using CrcSlices = std::array<std::array<std::uint16_t, 256>, 8>;

constexpr CrcSlices MakeCrcSlices() {
  CrcSlices t{};
  for (unsigned b = 0; b < 256; ++b) {
    // The byte step from a zero register is the table entry of the byte.
    t[0][b] = CrcAccumulate(static_cast<std::uint8_t>(b), 0);
  }
  for (std::size_t k = 1; k < t.size(); ++k) {
    for (unsigned b = 0; b < 256; ++b) {
      const std::uint16_t prev = t[k - 1][b];
      t[k][b] = static_cast<std::uint16_t>((prev >> 8) ^ t[0][prev & 0xFF]);
    }
  }
  return t;
}

inline constexpr CrcSlices kCrcSlices = MakeCrcSlices();

inline std::uint16_t CrcAccumulateSliced(const std::uint8_t* data, std::size_t n,
                                         std::uint16_t crc) {
  const CrcSlices& t = kCrcSlices;
  while (n >= 8) {
    std::uint64_t x;
    std::memcpy(&x, data, 8);  // little endian (payload codec, codec.h)
    x ^= crc;
    crc = static_cast<std::uint16_t>(
        t[7][x & 0xFF] ^ t[6][(x >> 8) & 0xFF] ^ t[5][(x >> 16) & 0xFF] ^ t[4][(x >> 24) & 0xFF] ^
        t[3][(x >> 32) & 0xFF] ^ t[2][(x >> 40) & 0xFF] ^ t[1][(x >> 48) & 0xFF] ^ t[0][x >> 56]);
    data += 8;
    n -= 8;
  }
  for (std::size_t i = 0; i < n; ++i) {
    crc = static_cast<std::uint16_t>((crc >> 8) ^ t[0][(crc ^ data[i]) & 0xFF]);
  }
  return crc;
}

}  // namespace detail

constexpr std::uint16_t CrcAccumulate(const std::uint8_t* data, std::size_t n, std::uint16_t crc) {
  if (!std::is_constant_evaluated()) return detail::CrcAccumulateSliced(data, n, crc);
  for (std::size_t i = 0; i < n; ++i) crc = CrcAccumulate(data[i], crc);
  return crc;
}

constexpr std::uint16_t CrcAccumulate(std::string_view s, std::uint16_t crc) {
  for (char c : s) crc = CrcAccumulate(static_cast<std::uint8_t>(c), crc);
  return crc;
}

/// A field as it appears in the message definition (for CRC_EXTRA only).
struct FieldDef {
  std::string_view type;  ///< base C type as in the XML: "uint8_t", "float", "char", ...
  std::string_view name;
  std::uint8_t array_length = 0;  ///< 0 for a scalar
};

/// CRC_EXTRA of a message from its name and base fields in wire order
/// (sorted by type size, largest first, stable; extensions excluded).
constexpr std::uint8_t ComputeCrcExtra(std::string_view message_name,
                                       std::span<const FieldDef> wire_fields) {
  std::uint16_t crc = kCrcInit;
  crc = CrcAccumulate(message_name, crc);
  crc = CrcAccumulate(std::uint8_t{' '}, crc);
  for (const FieldDef& f : wire_fields) {
    crc = CrcAccumulate(f.type, crc);
    crc = CrcAccumulate(std::uint8_t{' '}, crc);
    crc = CrcAccumulate(f.name, crc);
    crc = CrcAccumulate(std::uint8_t{' '}, crc);
    if (f.array_length > 0) crc = CrcAccumulate(f.array_length, crc);
  }
  return static_cast<std::uint8_t>((crc & 0xFF) ^ (crc >> 8));
}

constexpr std::uint8_t ComputeCrcExtra(std::string_view message_name,
                                       std::initializer_list<FieldDef> wire_fields) {
  return ComputeCrcExtra(message_name,
                         std::span<const FieldDef>(wire_fields.begin(), wire_fields.size()));
}

}  // namespace ugv::mavlink
