#pragma once
// Little-endian payload writing and reading. The reader returns zero for bytes
// beyond the received length: that is MAVLink v2's zero-fill of truncated
// payloads and of extension fields an older sender does not know.

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

namespace ugv::mavlink {

static_assert(std::endian::native == std::endian::little,
              "the payload codec copies little-endian values directly");

class PayloadWriter {
 public:
  explicit PayloadWriter(std::span<std::uint8_t> buf) : buf_(buf) {}
  template <class T>
  void Put(T v) {
    std::memcpy(buf_.data() + pos_, &v, sizeof(T));
    pos_ += sizeof(T);
  }
  template <class T, std::size_t N>
  void PutArray(const std::array<T, N>& a, std::size_t count = N) {
    for (std::size_t i = 0; i < count; ++i) Put(a[i]);
  }
  std::size_t size() const { return pos_; }

 private:
  std::span<std::uint8_t> buf_;
  std::size_t pos_ = 0;
};

class PayloadReader {
 public:
  PayloadReader(const std::uint8_t* data, std::size_t len) : data_(data), len_(len) {}
  template <class T>
  T Get() {
    std::array<std::uint8_t, sizeof(T)> tmp{};
    if (pos_ < len_) std::memcpy(tmp.data(), data_ + pos_, std::min(sizeof(T), len_ - pos_));
    pos_ += sizeof(T);
    T v;
    std::memcpy(&v, tmp.data(), sizeof(T));
    return v;
  }
  template <class T, std::size_t N>
  void GetArray(std::array<T, N>& a, std::size_t count = N) {
    for (std::size_t i = 0; i < count; ++i) a[i] = Get<T>();
  }

 private:
  const std::uint8_t* data_;
  std::size_t len_;
  std::size_t pos_ = 0;
};

}  // namespace ugv::mavlink
