#pragma once
// Storage in RAM: a few files in fixed buffers (no heap for the data), for the
// emulated microcontroller image and replay runs (docs/firmware.md). The content
// is lost at power-off, as that of an unmounted card would be; appends beyond a
// file's capacity fail (the logger reports it).

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "ugv/firmware/hal.h"

namespace ugv::firmware {

class RamStorage final : public Storage {
 public:
  static constexpr std::size_t kMaxFiles = 4;
  static constexpr std::size_t kFileCapacity = 2048;
  static constexpr std::size_t kMaxName = 31;

  bool Mount(std::string* reason) override;
  std::vector<FileInfo> List() override;
  bool ReadFile(std::string_view name, std::string* content, std::string* reason) override;
  bool WriteFileAtomic(std::string_view name, std::string_view content) override;
  bool Remove(std::string_view name) override;
  int CreateNew(std::string_view name) override;
  bool Append(int handle, std::span<const char> bytes) override;
  void Close(int) override {}

 private:
  struct File {
    bool used = false;
    std::array<char, kMaxName + 1> name{};
    std::array<char, kFileCapacity> data{};
    std::size_t size = 0;
  };
  File* Find(std::string_view name);
  File* Create(std::string_view name);
  std::array<File, kMaxFiles> files_{};
};

}  // namespace ugv::firmware
