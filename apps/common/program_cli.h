#pragma once
// The command-line contract of ugv-firmware and ugv-companion: --help and
// --version print to stdout and exit 0; a bad option or value prints one line
// "<program>: error: ..." to stderr and exits 1. Number options are checked to
// be finite and in range (CLI::Range lets NaN through).

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>

#ifndef UGV_VERSION
#error "UGV_VERSION must be defined by the build (the project version)"
#endif

namespace ugv::cli {

/// "<program> <version>", the answer to --version (the version of the project).
inline std::string VersionLine(const std::string& program) { return program + " " + UGV_VERSION; }

/// Prints "<program>: error: <message>" as one line on stderr.
inline void PrintError(const char* program, std::string message) {
  for (char& c : message) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  while (!message.empty() && message.back() == ' ') message.pop_back();
  std::fprintf(stderr, "%s: error: %s\n", program, message.c_str());
}

/// Check of a number option: a finite number in [lo, hi] (`unit` follows the bounds).
inline CLI::Validator FiniteRange(double lo, double hi, const std::string& unit = "") {
  const std::string range = fmt::format("{} to {}{}", lo, hi, unit.empty() ? "" : " " + unit);
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        double v = 0.0;
        if (!CLI::detail::lexical_cast(text, v))
          return fmt::format("'{}' is not a number ({})", text, range);
        if (!std::isfinite(v)) return fmt::format("'{}' is not a finite number ({})", text, range);
        if (v < lo || v > hi) return fmt::format("{} is out of range ({})", text, range);
        return std::string();
      },
      "in " + range);
}

/// Check of an integer option: a whole number (digits, an optional leading '-' when
/// lo < 0) in [lo, hi]. CLI11 alone converts "-1" to an unsigned option's maximum.
inline CLI::Validator IntegerRange(long long lo, unsigned long long hi) {
  const std::string range = fmt::format("an integer from {} to {}", lo, hi);
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        const bool negative = !text.empty() && text.front() == '-';
        const std::string digits = negative ? text.substr(1) : text;
        if (digits.empty() || digits.size() > 20 ||
            digits.find_first_not_of("0123456789") != std::string::npos || (negative && lo >= 0)) {
          return fmt::format("'{}' is not {}", text, range);
        }
        errno = 0;
        const unsigned long long magnitude = std::strtoull(digits.c_str(), nullptr, 10);
        const bool too_big =
            errno == ERANGE ||
            (negative ? magnitude > static_cast<unsigned long long>(-lo) : magnitude > hi);
        if (too_big) return fmt::format("{} is out of range ({})", text, range);
        return std::string();
      },
      range);
}

/// Parses the command line. Returns the exit status when the program must stop
/// now (help or version: 0; a bad option: 1, after its one-line error).
inline std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv,
                                           const char* program) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    PrintError(program, fmt::format("{} (see '{} --help')", e.what(), program));
    return 1;
  }
  return std::nullopt;
}

}  // namespace ugv::cli
