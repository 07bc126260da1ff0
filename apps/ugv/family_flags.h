#pragma once
// The model-family flags of `ugv identify` and `ugv benchmark`: --model and
// one flag per option row of the registered families (the library's table,
// src/ugv/sysid/identify.h, says each one's type, range, default and help).

#include <CLI/CLI.hpp>
#include <map>
#include <string>

namespace ugv::cli {

struct FamilyFlags {
  std::string model;                         ///< the family; empty: implied by the options
  std::map<std::string, std::string> value;  ///< family options, by name
  std::map<std::string, bool> flag;          ///< family flags, by name
};

/// Adds --model and the option flags to `app`.
void AddFamilyFlags(CLI::App& app, FamilyFlags& f);
/// The options given on the command line, by name ("" for a flag).
std::map<std::string, std::string> GivenFamilyOptions(const FamilyFlags& f, const CLI::App& app);
/// The families and the named choices of their options, for --help.
std::string FamilyFooter();

}  // namespace ugv::cli
