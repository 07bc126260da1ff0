#pragma once
// Input and output files. Inputs: one policy for what a reader may open and how
// much it may read. Outputs: names built from user-given names (mission, channel
// and experiment names) stay inside the output directory, and files are written
// atomically so that a failure never leaves a half-written file or a temporary
// behind.

#include <optional>
#include <string>

namespace ugv {

/// `name` with every character outside [A-Za-z0-9_.-] replaced by '_', leading
/// dots and underscores dropped and ".." turned into "_", so the result has no
/// separator, no "..", does not start with a dot, and stays a file name in the
/// directory it is joined to ("../../escaped" -> "escaped"); "unnamed" for an
/// empty result.
std::string SafeFileStem(const std::string& name);

// Input files, one policy for every reader (CSV, YAML, model JSON, .mat, bags,
// signing keys, a manifest's `file:` entries): only regular files are read,
// after following symbolic links. A device reports size 0 (so no size limit would
// hold for /dev/zero) and a FIFO blocks its reader in open() until a writer comes;
// both are refused by type before they are opened.

/// What `path` is when it is not a regular file after following symbolic links:
/// "a directory", "a character device", "a block device", "a FIFO", "a socket"
/// or "not a regular file"; empty for a regular file and for a path that does not
/// exist or cannot be examined (each reader says so in its own terms).
std::string NonRegularFileType(const std::string& path);

/// Refuses, before a reader opens it, a `path` that exists but is not a regular
/// file ("PATH: is a directory, not a regular file (KIND must be one)") or is
/// larger than `max_bytes`; `kind` names the file type in the message ("a YAML
/// file"). A missing file is left to the reader (its own "cannot open" message).
void CheckInputFile(const std::string& path, unsigned long long max_bytes, const char* kind);

/// Refuses a `path` given by setting `where` (a manifest entry, a data source)
/// that exists but is not a regular file: "WHERE: 'PATH' is a FIFO, not a regular file".
void RequireRegularFile(const std::string& path, const std::string& where);

/// The whole content of the regular file `path`, read under CheckInputFile's
/// policy: the file is opened without blocking (a FIFO put in its place after the
/// check cannot hang the reader), its type and size are checked again on the open
/// descriptor, and at most `max_bytes` + 1 bytes are read, so a file that grows
/// while it is read is refused too. std::nullopt when it cannot be opened (missing,
/// no permission): the reader says so in its own terms.
std::optional<std::string> ReadInputFile(const std::string& path, unsigned long long max_bytes,
                                         const char* kind);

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
