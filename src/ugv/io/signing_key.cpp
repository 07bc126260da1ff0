#include "ugv/io/signing_key.h"

#include <fmt/format.h>

#include <fstream>
#include <sstream>

#include "ugv/core/error.h"

namespace ugv::io {

mavlink::SecretKey ReadSigningKeyFile(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("{} {}: cannot open the file", what, path));
  std::stringstream ss;
  ss << in.rdbuf();
  const auto key = mavlink::ParseHexKey(ss.str());
  if (!key) {
    throw InputError(
        fmt::format("{} {}: expected the 32-byte secret as 64 hexadecimal characters", what, path));
  }
  return *key;
}

}  // namespace ugv::io
