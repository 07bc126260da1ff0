#include "family_flags.h"

#include <fmt/format.h>

#include <cmath>

#include "command.h"
#include "ugv/sysid/identify.h"

namespace ugv::cli {
namespace {

// One flag per option row of the registered families: the library's table
// says its type, range, default and help.
void AddOptionRows(CLI::App& app, FamilyFlags& o) {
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
std::string FamilyFooterText() {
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

}  // namespace

void AddFamilyFlags(CLI::App& app, FamilyFlags& f) {
  std::string families;
  for (const auto& family : ModelFamilies()) {
    if (!families.empty()) families += ", ";
    families += family->name();
  }
  app.add_option("--model", f.model, families + " (default: what the options imply, else auto)");
  AddOptionRows(app, f);
}

std::map<std::string, std::string> GivenFamilyOptions(const FamilyFlags& f, const CLI::App& app) {
  std::map<std::string, std::string> given;
  for (const auto& [name, text] : f.value)
    if (app.get_option("--" + name)->count() > 0) given[name] = text;
  for (const auto& [name, on] : f.flag)
    if (on) given[name] = "";
  return given;
}

std::string FamilyFooter() { return FamilyFooterText(); }

}  // namespace ugv::cli
