// ugv-lockstep: the host side of the lockstep check (docs/firmware.md, "Lockstep
// check"). `record FILE` writes the recorded stream (lockstep_scenario.h);
// `run FILE` replays it through the host build of the firmware core and prints
// what the core did, the lines the Cortex-M4F image ugv_lockstep_mps2.elf prints
// for the same file.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "program_cli.h"
#include "ugv/core/error.h"
#include "ugv/core/files.h"
#include "ugv/firmware/lockstep.h"
#include "ugv/firmware/lockstep_scenario.h"

namespace {

constexpr const char* kProgram = "ugv-lockstep";
constexpr unsigned long long kMaxStreamBytes = 64ull << 20;

void WriteStdout(void*, const char* text, std::size_t len) { std::fwrite(text, 1, len, stdout); }

int Record(const std::string& path, std::uint64_t seed) {
  ugv::firmware::LockstepScenarioOptions o;
  o.seed = seed;
  const std::vector<std::uint8_t> bytes = ugv::firmware::MakeLockstepScenario(o);
  ugv::WriteFileAtomically(path, std::string(bytes.begin(), bytes.end()));
  std::fprintf(stderr, "%s: wrote %s (%zu bytes)\n", kProgram, path.c_str(), bytes.size());
  return 0;
}

int Run(const std::string& path) {
  ugv::CheckInputFile(path, kMaxStreamBytes, "a lockstep stream");
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    ugv::cli::PrintError(kProgram, path + ": cannot open");
    return 1;
  }
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                        std::istreambuf_iterator<char>());
  const ugv::firmware::LockstepResult r = ugv::firmware::RunLockstep(bytes, &WriteStdout, nullptr);
  std::fflush(stdout);
  if (!r.ok) {
    ugv::cli::PrintError(kProgram, fmt::format("{}: {} at byte {}", path, r.error, r.error_offset));
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "ugv-lockstep: record the lockstep stream, or replay one through the host build of the "
      "firmware core"};
  app.set_version_flag("--version", ugv::cli::VersionLine(kProgram), "Print the version and exit");
  app.require_subcommand(1);
  std::string record_path, run_path;
  std::uint64_t seed = 1;
  CLI::App* record =
      app.add_subcommand("record", "Write the recorded stream (companion session and sensors)");
  record->add_option("FILE", record_path, "Output stream file")->required();
  record->add_option("--seed", seed, "Seed of the sensor noise")
      ->capture_default_str()
      ->check(ugv::cli::IntegerRange(0, std::numeric_limits<std::uint64_t>::max()));
  CLI::App* run =
      app.add_subcommand("run", "Replay a stream through the firmware core; the output on stdout");
  run->add_option("FILE", run_path, "Stream file")->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    ugv::cli::PrintError(kProgram, e.what());
    return 1;
  }
  try {
    if (*record) return Record(record_path, seed);
    return Run(run_path);
  } catch (const std::exception& e) {
    ugv::cli::PrintError(kProgram, e.what());
    return 1;
  }
}
