#pragma once
// The MAVLink signing secret on disk (docs/firmware.md, "Signing"): a text file
// holding the 32-byte key as 64 hexadecimal characters (surrounding white space
// allowed).

#include <string>

#include "ugv/mavlink/signing.h"

namespace ugv::io {

/// A key file holds 64 characters and some white space; it is read through the
/// input-file policy (src/ugv/core/files.h: regular files only) and at most this
/// many bytes (+1 to tell a longer file) are read.
inline constexpr unsigned long long kMaxSigningKeyFileBytes = 256;

/// Reads the key; throws InputError "WHAT PATH: ..." when the file cannot be read,
/// is not a regular file (a directory, /dev/zero, a FIFO), is longer than
/// kMaxSigningKeyFileBytes or does not hold exactly one 64-hex-character key. `what` names the
/// setting the path came from.
mavlink::SecretKey ReadSigningKeyFile(const std::string& path,
                                      const std::string& what = "signing key file");

}  // namespace ugv::io
