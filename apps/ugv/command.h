#pragma once
// `ugv` subcommands register themselves: each cmd_*.cpp defines one Command and
// calls RegisterCommand at static-initialisation time, so adding a command
// touches no shared file.

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "ugv/core/text.h"

namespace ugv::cli {

/// Runs the parsed command; returns the process exit status.
using RunFn = std::function<int()>;

struct Command {
  std::string name;
  std::string description;
  int order = 100;  ///< position in `ugv --help`
  /// Adds the command's options to `app` and returns what runs it.
  std::function<RunFn(CLI::App& app)> setup;
};

bool RegisterCommand(Command c);
const std::vector<Command>& Commands();

/// The arguments after `ugv` as given (set by main before a command runs):
/// what a command records as the command line that made its output.
const std::vector<std::string>& CommandArgs();
void SetCommandArgs(std::vector<std::string> args);

/// "a,b,c" lists (ugv/core/text.h); the flag is the `where` of their messages.
using ::ugv::ParseDoubleList;
using ::ugv::ParseIntList;
using ::ugv::SplitList;

/// "TITLE:\n  name1   summary1\n  name2   summary2\n" (names aligned): the
/// choices of a registry for a command's help footer.
std::string ChoiceTable(const std::string& title,
                        const std::vector<std::pair<std::string, std::string>>& rows);

}  // namespace ugv::cli
