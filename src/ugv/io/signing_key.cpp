#include "ugv/io/signing_key.h"

#include <fmt/format.h>

#include <optional>

#include "ugv/core/error.h"
#include "ugv/core/files.h"

namespace ugv::io {

mavlink::SecretKey ReadSigningKeyFile(const std::string& path, const std::string& what) {
  const std::string where = what + " " + path;
  std::optional<std::string> text;
  try {
    text = ReadInputFile(path, kMaxSigningKeyFileBytes, "a signing key file");
  } catch (const InputError& e) {
    throw InputError(fmt::format("{} {}", what, e.what()));
  }
  if (!text) throw InputError(fmt::format("{}: cannot open the file", where));
  const auto key = mavlink::ParseHexKey(*text);
  if (!key) {
    throw InputError(
        fmt::format("{}: expected the 32-byte secret as 64 hexadecimal characters", where));
  }
  return *key;
}

}  // namespace ugv::io
