#pragma once
// Output files: names built from user-given names (mission, channel and
// experiment names) stay inside the output directory, and files are written
// atomically so that a failure never leaves a half-written file or a
// temporary behind.

#include <string>

namespace ugv {

/// `name` with every character outside [A-Za-z0-9_.-] replaced by '_', leading
/// dots and underscores dropped and ".." turned into "_", so the result has no
/// separator, no "..", does not start with a dot, and stays a file name in the
/// directory it is joined to ("../../escaped" -> "escaped"); "unnamed" for an
/// empty result.
std::string SafeFileStem(const std::string& name);

/// Refuses, before a reader opens it, a `path` that is a directory or larger than
/// `max_bytes`; `kind` names the file type in the message ("a YAML file").
/// A missing file is left to the reader (its own "cannot open" message).
void CheckInputFile(const std::string& path, unsigned long long max_bytes, const char* kind);

/// Writes `text` to `path` through a temporary file beside it (".NAME.tmp-PID-N",
/// a name no other writer uses) renamed over it, so that a reader sees the old
/// file or the new one, never a part; the temporary is removed on any failure.
/// A symbolic link keeps naming its file, which gets the new text; a file that
/// is replaced keeps its permissions. A device or pipe (/dev/null, a FIFO) is
/// written in place: renaming over it would replace the device with a regular
/// file. Throws InputError naming `path` for an empty path, a directory, or a
/// failed write or rename. The rest of the output policy: output_files.h.
void WriteFileAtomically(const std::string& path, const std::string& text);

}  // namespace ugv
