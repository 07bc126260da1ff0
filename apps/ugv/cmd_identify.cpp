// ugv identify: the flags become an IdentifyRequest (src/ugv/sysid/identify.h);
// the library fits, scores and reports; the model is written to --out.

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <map>
#include <memory>
#include <mutex>

#include "command.h"
#include "data_flags.h"
#include "family_flags.h"
#include "interrupt.h"
#include "output_paths.h"
#include "ugv/core/error.h"
#include "ugv/sysid/identify.h"
#include "ugv/sysid/narx/nonlinearity.h"

namespace ugv::cli {
namespace {

struct Options {
  DataFlags data;
  FamilyFlags family;
  std::string out;
  bool json = false;
};

// The command as given; --json changes only what is printed, not the model,
// so it is left out and the same command with or without it records the same.
std::string RecordedCommand() {
  std::string line = "ugv";
  for (const std::string& a : CommandArgs())
    if (a != "--json") line += " " + a;
  return line;
}

// Progress only on a terminal, so that pipes and --json stay clean.
void AttachProgress(IdentifyRequest& r, std::mutex& print_mutex) {
  if (isatty(fileno(stderr)) == 0) return;
  r.status = [](const std::string& note) { std::fprintf(stderr, "  %s\n", note.c_str()); };
  r.progress = [&print_mutex](const FitProgress& p) {
    std::lock_guard<std::mutex> lock(print_mutex);
    if (p.stage.rfind("auto ", 0) == 0)  // a new family of the automatic choice
      std::fprintf(stderr, "\r%90s\r  family %d: %s\n", "", p.iteration, p.stage.c_str() + 5);
    else
      std::fprintf(stderr, "\r  output %d: %-7s %4d  cost %-12.6g (Ctrl-C keeps the best so far)",
                   p.output + 1, p.stage.c_str(), p.iteration, p.cost);
    std::fflush(stderr);
  };
}

int Run(const Options& o, const CLI::App& app) {
  IdentifyRequest r;
  r.family = o.family.model;
  r.option_prefix = "--";
  r.options = GivenFamilyOptions(o.family, app);
  r.Validate();
  CheckOutputFile(o.out, "--out");  // before minutes of fitting
  CommandPaths paths;
  paths.Dataset("--data", o.data.source.path).Dataset("--val-data", o.data.source.val_path);
  for (const auto& [name, text] : r.options) paths.Input("--" + name, text);  // --init MODEL.json
  paths.Output("--out", o.out).Check();
  OutputTarget target(o.out);
  r.data = LoadDataSource(o.data.Resolve());
  r.command_line = RecordedCommand();
  r.data_path = o.data.source.path;
  std::mutex print_mutex;
  AttachProgress(r, print_mutex);
  r.interrupt = InterruptScope::flag();
  auto scope = std::make_unique<InterruptScope>();
  const IdentifyResult result = Identify(r);
  if (r.progress) std::fprintf(stderr, "\r%90s\r", "");
  // An interrupted fit never replaces an existing model: it goes beside it.
  const std::string written = result.interrupted ? target.Partial() : o.out;
  result.Save(written);
  scope.reset();
  WarnAboutFit("identify", result.estimation, result.validation ? &*result.validation : nullptr);
  if (o.json)
    fmt::print("{}\n", result.ReportJson().dump(2));
  else
    fmt::print("{}fit time {:.2f} s; model written to {}\n", result.ReportText(), result.fit_time_s,
               written);
  if (!result.interrupted && !InterruptScope::requested()) return kExitOk;
  std::fflush(stdout);
  fmt::print(stderr, "ugv identify: interrupted: the best model so far was written to {}{}\n",
             written, written == o.out ? "" : fmt::format(" (--out {} is kept)", o.out));
  return InterruptScope::signal_number() ? InterruptScope::exit_code() : kExitInterrupted + SIGINT;
}

const bool kRegistered = RegisterCommand({
    "identify",
    "Identify a model (ARX, NARX of " + NonlinearityTypeList() +
        ", neural state space, grey box; chosen automatically without structure flags) and save it",
    20,
    [](CLI::App& app) -> RunFn {
      auto o = std::make_shared<Options>();
      AddDataFlags(app, o->data);
      AddFamilyFlags(app, o->family);
      app.footer(FamilyFooter);
      app.add_option("--out", o->out, "Model file to write (JSON)")->required();
      app.add_flag("--json", o->json, "Print one JSON object with the fit report on stdout");
      return [o, &app]() { return Run(*o, app); };
    },
});

}  // namespace
}  // namespace ugv::cli
