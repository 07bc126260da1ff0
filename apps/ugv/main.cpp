// ugv: the command-line entry point. Argument parsing and wiring only.

#include <cstdio>
#include <exception>
#include <map>

#include <fmt/format.h>

#include "command.h"
#include "ugv/core/error.h"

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

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (!item.empty()) out.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::vector<int> ParseIntList(const std::string& text, const std::string& flag) {
  std::vector<int> out;
  for (const auto& item : SplitList(text)) {
    std::size_t used = 0;
    int v = 0;
    try {
      v = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || item.empty())
      throw InputError(fmt::format("{}: '{}' is not an integer", flag, item));
    out.push_back(v);
  }
  if (out.empty()) throw InputError(fmt::format("{}: expected a comma-separated list of integers", flag));
  return out;
}

std::vector<double> ParseDoubleList(const std::string& text, const std::string& flag) {
  std::vector<double> out;
  for (const auto& item : SplitList(text)) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || item.empty()) throw InputError(fmt::format("{}: '{}' is not a number", flag, item));
    out.push_back(v);
  }
  if (out.empty()) throw InputError(fmt::format("{}: expected a comma-separated list of numbers", flag));
  return out;
}

}  // namespace ugv::cli

int main(int argc, char** argv) {
  using namespace ugv::cli;
  CLI::App app{
      "ugv: the toolchain for a DFRobot Devastator tracked robot: record experiments on the digital\n"
      "twin, identify ARX/NARX plant models, simulate APF guidance with SMC/PID control, and run the\n"
      "firmware/companion stack in software-in-the-loop."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("ugv ") + UGV_VERSION);
  std::vector<Command> commands = Commands();
  std::stable_sort(commands.begin(), commands.end(), [](const Command& a, const Command& b) { return a.order < b.order; });
  std::map<CLI::App*, RunFn> runners;
  for (const Command& c : commands) {
    CLI::App* sub = app.add_subcommand(c.name, c.description);
    runners[sub] = c.setup(*sub);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "ugv: error: %s (see 'ugv --help')\n", e.what());
    return e.get_exit_code() == 0 ? 2 : e.get_exit_code();
  }
  for (auto& [sub, run] : runners) {
    if (!sub->parsed()) continue;
    try {
      return run();
    } catch (const ugv::InputError& e) {
      std::fprintf(stderr, "ugv %s: error: %s\n", sub->get_name().c_str(), e.what());
      return 1;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "ugv %s: error: %s\n", sub->get_name().c_str(), e.what());
      return 1;
    }
  }
  return 0;
}
