// ugv: the command-line entry point. Argument parsing and wiring only.

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <map>

#include "command.h"
#include "interrupt.h"
#include "ugv/control/controller.h"
#include "ugv/core/error.h"
#include "ugv/core/text.h"

namespace ugv::cli {

namespace {
std::vector<Command>& Registry() {
  static std::vector<Command> commands;
  return commands;
}
}  // namespace

bool RegisterCommand(Command c) {
  Registry().push_back(std::move(c));
  return true;
}
const std::vector<Command>& Commands() { return Registry(); }

namespace {
std::vector<std::string>& Args() {
  static std::vector<std::string> args;
  return args;
}
}  // namespace

const std::vector<std::string>& CommandArgs() { return Args(); }
void SetCommandArgs(std::vector<std::string> args) { Args() = std::move(args); }

std::string ChoiceTable(const std::string& title,
                        const std::vector<std::pair<std::string, std::string>>& rows) {
  std::size_t width = 0;
  for (const auto& r : rows) width = std::max(width, r.first.size());
  std::string s = title + ":\n";
  for (const auto& r : rows) s += fmt::format("  {:<{}}  {}\n", r.first, width, r.second);
  return s;
}

}  // namespace ugv::cli

namespace {

bool IsNonFiniteNumber(const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  return !text.empty() && end == text.c_str() + text.size() && !std::isfinite(v);
}

// Numeric options (CLI11 types them INT/UINT/FLOAT, or a unit name such as HZ;
// strings are TEXT or DIR)
// must be finite: CLI11 itself accepts "nan" and "inf" for a double.
void RejectNonFiniteValues(const CLI::App& sub) {
  for (const CLI::Option* opt : sub.get_options()) {
    const std::string type = opt->get_type_name();
    if (type == "TEXT" || type == "DIR" || type.empty() || type.find('|') != std::string::npos)
      continue;
    for (const std::string& r : opt->results()) {
      if (IsNonFiniteNumber(r))
        throw CLI::ValidationError(opt->get_name(), fmt::format("'{}' is not a finite number", r));
      // CLI11 wraps "-1" into 2^64 - 1 for an unsigned option.
      if (type == "UINT" && r.find('-') != std::string::npos)
        throw CLI::ValidationError(opt->get_name(), fmt::format("'{}' must not be negative", r));
    }
  }
}

// CLI11's messages name neither the command nor always the option; one line
// "ugv COMMAND: error: ..." names both.
std::string DescribeParseError(const CLI::ParseError& e) {
  std::string what = e.what();
  while (!what.empty() && (what.back() == '\n' || what.back() == ' ')) what.pop_back();
  for (char& c : what)
    if (c == '\n') c = ' ';
  // CLI11's range check says "Value abc not in range 1 to 10" for a word too.
  const std::string head = "Value ", mid = " not in range ";
  const auto at = what.find(head);
  const auto in = at == std::string::npos ? std::string::npos : what.find(mid, at + head.size());
  if (in != std::string::npos) {
    const std::string value = what.substr(at + head.size(), in - at - head.size());
    char* end = nullptr;
    std::strtod(value.c_str(), &end);
    if (value.empty() || end != value.c_str() + value.size())
      what = what.substr(0, at) + "'" + ugv::Excerpt(value) + "' is not a number (expected " +
             what.substr(in + mid.size()) + ")";
    else
      what = what.substr(0, at + head.size()) + ugv::Excerpt(value) + what.substr(in);
  }
  // "Could not convert: --lowpass = VALUE": the value quoted as an excerpt.
  const std::string convert = "Could not convert: ", equals = " = ";
  const auto eq = what.rfind(convert, 0) == 0 ? what.find(equals) : std::string::npos;
  if (eq != std::string::npos)
    what = what.substr(0, eq + equals.size()) + ugv::Excerpt(what.substr(eq + equals.size()));
  return what;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace ugv::cli;
  std::string controllers;  // as the controller registry lists them
  for (const auto& n : ugv::ControllerNames()) controllers += (controllers.empty() ? "" : "/") + n;
  CLI::App app{
      "ugv: the toolchain for a DFRobot Devastator tracked robot: record experiments on the "
      "digital\n"
      "twin, identify ARX/NARX plant models, simulate APF guidance with " +
      controllers +
      " control,\n"
      "and run the firmware/companion stack in software-in-the-loop."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("ugv ") + UGV_VERSION);
  app.footer(
      "Exit status: 0 success, 1 error, 2 bad command line, 3 mission failed, 130/143 "
      "interrupted (docs/cli.md). 'ugv help COMMAND' = 'ugv COMMAND --help'.");
  std::vector<Command> commands = Commands();
  std::stable_sort(commands.begin(), commands.end(),
                   [](const Command& a, const Command& b) { return a.order < b.order; });
  std::map<CLI::App*, RunFn> runners;
  std::string names;
  for (const Command& c : commands) {
    CLI::App* sub = app.add_subcommand(c.name, c.description);
    runners[sub] = c.setup(*sub);
    names += (names.empty() ? "" : ", ") + c.name;
  }
  std::vector<std::string> args(argv + 1, argv + argc);
  // `ugv help [COMMAND]` is `ugv [COMMAND] --help`.
  if (!args.empty() && args[0] == "help") {
    args.erase(args.begin());
    if (args.size() > 1) {
      std::fprintf(stderr, "ugv: error: 'ugv help' takes at most one command (see 'ugv --help')\n");
      return kExitUsage;
    }
    args.push_back("--help");
  }
  const bool known = std::any_of(commands.begin(), commands.end(), [&](const Command& c) {
    return !args.empty() && c.name == args[0];
  });
  if (!args.empty() && !args[0].empty() && args[0][0] != '-' && !known) {
    std::fprintf(stderr, "ugv: error: unknown command '%s' (commands: %s; see 'ugv --help')\n",
                 args[0].c_str(), names.c_str());
    return kExitUsage;
  }
  SetCommandArgs(args);
  // CLI11 parses a reversed vector.
  std::vector<std::string> reversed(args.rbegin(), args.rend());
  CLI::App* active = nullptr;
  try {
    app.parse(reversed);
    for (auto& [sub, run] : runners)
      if (sub->parsed()) {
        active = sub;
        RejectNonFiniteValues(*sub);
      }
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string command = "ugv";
    for (auto& [sub, run] : runners)
      if (sub->parsed()) command = "ugv " + sub->get_name();
    if (dynamic_cast<const CLI::RequiredError*>(&e) != nullptr && command == "ugv")
      std::fprintf(stderr, "ugv: error: give a command (commands: %s; see 'ugv --help')\n",
                   names.c_str());
    else
      std::fprintf(stderr, "%s: error: %s (see '%s --help')\n", command.c_str(),
                   DescribeParseError(e).c_str(), command.c_str());
    return kExitUsage;
  }
  if (active == nullptr) return kExitUsage;
  try {
    return runners[active]();
  } catch (const std::exception& e) {
    std::fflush(stdout);
    std::fprintf(stderr, "ugv %s: error: %s\n", active->get_name().c_str(), e.what());
    return kExitError;
  }
}
