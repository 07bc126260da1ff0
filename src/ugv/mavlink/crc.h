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
// its field list at compile time and checked against common.xml's value.

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <string_view>

namespace ugv::mavlink {

inline constexpr std::uint16_t kCrcInit = 0xFFFF;

/// One step of CRC-16/MCRF4XX (the MAVLink "crc_accumulate").
constexpr std::uint16_t CrcAccumulate(std::uint8_t byte, std::uint16_t crc) {
  std::uint8_t tmp = static_cast<std::uint8_t>(byte ^ static_cast<std::uint8_t>(crc & 0xFF));
  tmp = static_cast<std::uint8_t>(tmp ^ static_cast<std::uint8_t>(tmp << 4));
  return static_cast<std::uint16_t>((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4));
}

constexpr std::uint16_t CrcAccumulate(const std::uint8_t* data, std::size_t n, std::uint16_t crc) {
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
                                       std::initializer_list<FieldDef> wire_fields) {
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

}  // namespace ugv::mavlink
