// ugv benchmark: the bundled identification benchmarks by their published
// protocols (src/ugv/sim/benchmark_suite.h): a model family (the default
// choice unless --model / options say otherwise) fitted once per seed, the
// validation free run scored as the benchmark's publications score it, the
// median and the best beside the published figures.

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "command.h"
#include "family_flags.h"
#include "interrupt.h"
#include "ugv/core/error.h"
#include "ugv/sim/benchmark_suite.h"

namespace ugv::cli {
namespace {

struct Options {
  FamilyFlags family;
  std::string cases;
  int seeds = 5;
  std::string data_dir = std::string(UGV_SOURCE_DIR) + "/data/benchmarks";
  std::string scratch;
  bool json = false;
};

int Run(const Options& o, const CLI::App& app) {
  BenchmarkRequest q;
  q.cases = SplitNameList(o.cases, "--case");
  q.family = o.family.model;
  q.options = GivenFamilyOptions(o.family, app);
  q.seeds = o.seeds;
  q.option_prefix = "--";
  if (isatty(fileno(stderr)) != 0)
    q.status = [](const std::string& note) { std::fprintf(stderr, "  %s\n", note.c_str()); };
  const std::string scratch =
      o.scratch.empty()
          ? (std::filesystem::temp_directory_path() / fmt::format("ugv_benchmark_{}", getpid()))
                .string()
          : o.scratch;
  q.interrupt = InterruptScope::flag();
  auto scope = std::make_unique<InterruptScope>();
  const std::vector<BenchmarkRun> runs = RunBenchmarks(q, BundledBenchmarks(o.data_dir, scratch));
  scope.reset();
  if (o.scratch.empty()) std::filesystem::remove_all(scratch);
  if (o.json)
    fmt::print("{}\n", BenchmarksJson(runs).dump(2));
  else
    fmt::print("{}", FormatBenchmarks(runs));
  if (!InterruptScope::requested()) return kExitOk;
  std::fprintf(stderr, "ugv benchmark: interrupted: the cases finished so far are shown\n");
  return InterruptScope::signal_number() ? InterruptScope::exit_code() : kExitInterrupted + SIGINT;
}

const bool kRegistered = RegisterCommand({
    "benchmark",
    "Run the bundled identification benchmarks by their published protocols (median and best "
    "over seeds, beside the published figures)",
    21,
    [](CLI::App& app) -> RunFn {
      auto o = std::make_shared<Options>();
      app.add_option(
          "--case", o->cases,
          "Benchmarks to run: NAME[,NAME] of " + BenchmarkCaseList() + " (default: all)");
      app.add_option("--seeds", o->seeds, "Fits per benchmark, seeds 1 .. N")
          ->default_val(5)
          ->check(CLI::Range(1, 1000));
      app.add_option("--data-dir", o->data_dir,
                     "Folder of the bundled benchmark data (cascaded_tanks/, dc_motor_generator/)")
          ->default_str("data/benchmarks of the source tree");
      app.add_option("--scratch", o->scratch,
                     "Folder for the generated positioning data (default: a temporary one, "
                     "removed afterwards)");
      AddFamilyFlags(app, o->family);
      app.footer(FamilyFooter);
      app.add_flag("--json", o->json, "Print one JSON array with every case on stdout");
      return [o, &app]() { return Run(*o, app); };
    },
});

}  // namespace
}  // namespace ugv::cli
