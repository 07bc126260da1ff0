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
#include "interrupt.h"
#include "ugv/core/error.h"
#include "ugv/sysid/identify.h"
#include "ugv/sysid/narx/nonlinearity.h"

namespace ugv::cli {
namespace {

struct Options {
  DataFlags data;
  std::string model;                         ///< the family; empty: implied by the options
  std::map<std::string, std::string> value;  ///< family options, by name
  std::map<std::string, bool> flag;          ///< family flags, by name
  std::string out;
  bool json = false;
};

// One flag per option row of the registered families: the library's table
// says its type, range, default and help.
void AddFamilyOptions(CLI::App& app, Options& o) {
  for (const IdentifyOption& row : AllIdentifyOptions()) {
    const std::string name = "--" + row.name;
    if (row.type == IdentifyOption::Type::kFlag) {
      app.add_flag(name, o.flag[row.name], row.help);
      continue;
    }
    CLI::Option* opt = app.add_option(name, o.value[row.name], row.help);
    if (!row.default_text.empty()) opt->default_str(row.default_text);
    if (row.type == IdentifyOption::Type::kText) continue;
    // Numeric type names make main's non-finite check apply (main.cpp).
    opt->type_name(row.list                                    ? "LIST"
                   : row.type == IdentifyOption::Type::kNumber ? "FLOAT"
                   : row.min >= 0                              ? "UINT"
                                                               : "INT");
    if (row.list || !std::isfinite(row.min) || !std::isfinite(row.max)) continue;
    if (row.type == IdentifyOption::Type::kInt)
      opt->check(CLI::Range(static_cast<long long>(row.min), static_cast<long long>(row.max)));
    else
      opt->check(CLI::Range(row.min, row.max));
  }
}

// The families, then the named choices of their options (nonlinearities, structures).
std::string Footer() {
  std::vector<std::pair<std::string, std::string>> families;
  std::string choices;
  for (const auto& f : ModelFamilies()) {
    families.emplace_back(f->name(), f->summary());
    for (const ModelFamily::Choices& c : f->choices())
      choices +=
          fmt::format("\n{}", ChoiceTable(fmt::format("{} (--{})", c.title, c.option), c.rows));
  }
  return ChoiceTable("Model families (--model)", families) + choices;
}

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
  r.family = o.model;
  r.option_prefix = "--";
  for (const auto& [name, text] : o.value)
    if (app.get_option("--" + name)->count() > 0) r.options[name] = text;
  for (const auto& [name, on] : o.flag)
    if (on) r.options[name] = "";
  r.Validate();
  CheckOutputFile(o.out, "--out");  // before minutes of fitting
  r.data = LoadDataSource(o.data.Resolve());
  r.command_line = RecordedCommand();
  r.data_path = o.data.source.path;
  std::mutex print_mutex;
  AttachProgress(r, print_mutex);
  r.interrupt = InterruptScope::flag();
  auto scope = std::make_unique<InterruptScope>();
  const IdentifyResult result = Identify(r);
  scope.reset();
  if (r.progress) std::fprintf(stderr, "\r%90s\r", "");
  result.Save(o.out);
  WarnAboutFit("identify", result.estimation, result.validation ? &*result.validation : nullptr);
  if (o.json)
    fmt::print("{}\n", result.ReportJson().dump(2));
  else
    fmt::print("{}fit time {:.2f} s; model written to {}\n", result.ReportText(), result.fit_time_s,
               o.out);
  if (!result.interrupted && !InterruptScope::requested()) return kExitOk;
  std::fflush(stdout);
  std::fprintf(stderr, "ugv identify: interrupted: the best model so far was written to %s\n",
               o.out.c_str());
  return InterruptScope::signal_number() ? InterruptScope::exit_code() : kExitInterrupted + SIGINT;
}

const bool kRegistered = RegisterCommand({
    "identify",
    "Identify a model (ARX, NARX of " + NonlinearityTypeList() +
        ", grey box; chosen automatically without structure flags) and save it",
    20,
    [](CLI::App& app) -> RunFn {
      auto o = std::make_shared<Options>();
      AddDataFlags(app, o->data);
      std::string families;
      for (const auto& f : ModelFamilies()) families += (families.empty() ? "" : ", ") + f->name();
      app.add_option("--model", o->model,
                     families + " (default: what the options imply, else auto)");
      AddFamilyOptions(app, *o);
      app.footer(Footer);
      app.add_option("--out", o->out, "Model file to write (JSON)")->required();
      app.add_flag("--json", o->json, "Print one JSON object with the fit report on stdout");
      return [o, &app]() { return Run(*o, app); };
    },
});

}  // namespace
}  // namespace ugv::cli
