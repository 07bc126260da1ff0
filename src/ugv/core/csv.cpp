#include "ugv/core/csv.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>
#include <unordered_set>

#include "ugv/core/error.h"
#include "ugv/core/files.h"
#include "ugv/core/text.h"
#include "ugv/core/yaml_io.h"

namespace ugv {
namespace {

std::string Trim(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r')) --e;
  std::string out(s.substr(b, e - b));
  if (out.size() >= 2 && out.front() == '"' && out.back() == '"')
    out = out.substr(1, out.size() - 2);
  return out;
}

std::vector<std::string> SplitFields(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(Trim(std::string_view(line).substr(
        start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

}  // namespace

CsvTable CsvTable::Read(const std::string& path) {
  std::optional<std::string> text = ReadInputFile(path, kMaxCsvFileBytes, "a CSV file");
  if (!text) throw InputError(fmt::format("{}: cannot open file", path));
  std::istringstream in(std::move(*text));
  CsvTable t;
  t.path_ = path;
  std::string line;
  int line_no = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (Trim(line).empty()) continue;
    if (!have_header) {
      t.header_ = SplitFields(line);
      // A trailing comma gives one empty name at the end: accepted, ignored.
      std::unordered_set<std::string> seen;
      for (std::size_t i = 0; i < t.header_.size(); ++i) {
        const std::string& name = t.header_[i];
        if (name.empty() && i + 1 == t.header_.size() && i > 0) continue;
        if (name.empty())
          throw InputError(
              fmt::format("{}:{}: header column {} has no name", path, line_no, i + 1));
        if (!seen.insert(name).second)
          throw InputError(
              fmt::format("{}:{}: header names column '{}' twice", path, line_no, Excerpt(name)));
      }
      have_header = true;
      continue;
    }
    std::vector<std::string> fields = SplitFields(line);
    if (fields.size() != t.header_.size())
      throw InputError(fmt::format("{}:{}: ragged row: {} fields where the header has {}", path,
                                   line_no, fields.size(), t.header_.size()));
    t.rows_.push_back(std::move(fields));
    t.line_of_row_.push_back(line_no);
  }
  if (!have_header) throw InputError(fmt::format("{}: empty file (no header row)", path));
  if (t.rows_.empty()) throw InputError(fmt::format("{}: no data rows after the header", path));
  return t;
}

bool CsvTable::HasColumn(const std::string& name) const {
  for (const auto& h : header_)
    if (h == name && !name.empty()) return true;
  return false;
}

std::size_t CsvTable::Index(const std::string& name) const {
  for (std::size_t i = 0; i < header_.size(); ++i)
    if (header_[i] == name && !name.empty()) return i;
  std::string names;
  for (const auto& h : header_)
    if (!h.empty()) names += (names.empty() ? "" : ", ") + h;
  throw InputError(fmt::format("{}: no column '{}' (columns: {})", path_, name, names));
}

double CsvTable::Parse(std::size_t row, std::size_t col) const {
  const std::string& cell = rows_[row][col];
  const int line = line_of_row_[row];
  if (cell.empty())
    throw InputError(fmt::format("{}:{}: column '{}': empty cell", path_, line, header_[col]));
  double v = 0.0;
  const char* first = cell.data();
  const char* last = cell.data() + cell.size();
  if (*first == '+') ++first;
  auto [ptr, ec] = std::from_chars(first, last, v);
  if (ec == std::errc::result_out_of_range)
    throw InputError(fmt::format("{}:{}: column '{}': value '{}' is out of range", path_, line,
                                 header_[col], Excerpt(cell)));
  if (ec != std::errc() || ptr != last)
    throw InputError(fmt::format("{}:{}: column '{}': '{}' is not a number", path_, line,
                                 header_[col], Excerpt(cell)));
  if (!std::isfinite(v))
    throw InputError(fmt::format("{}:{}: column '{}': value '{}' is not finite", path_, line,
                                 header_[col], Excerpt(cell)));
  return v;
}

std::vector<double> CsvTable::Numbers(const std::string& name) const {
  const std::size_t col = Index(name);
  std::vector<double> out(rows_.size());
  for (std::size_t r = 0; r < rows_.size(); ++r) out[r] = Parse(r, col);
  return out;
}

std::vector<double> CsvTable::NumbersUntilEmpty(const std::string& name) const {
  const std::size_t col = Index(name);
  std::vector<double> out;
  std::size_t r = 0;
  for (; r < rows_.size() && !rows_[r][col].empty(); ++r) out.push_back(Parse(r, col));
  for (; r < rows_.size(); ++r)
    if (!rows_[r][col].empty())
      throw InputError(fmt::format("{}:{}: column '{}': value after an empty cell", path_,
                                   line_of_row_[r], name));
  if (out.empty()) throw InputError(fmt::format("{}: column '{}' has no values", path_, name));
  return out;
}

void WriteCsv(const std::string& path, const std::vector<std::string>& header,
              const std::vector<std::vector<double>>& columns, const std::vector<int>& decimals) {
  UGV_DEMAND(header.size() == columns.size());
  const std::size_t n = columns.empty() ? 0 : columns[0].size();
  for (const auto& c : columns) UGV_DEMAND(c.size() == n);
  std::string buf;
  for (std::size_t j = 0; j < header.size(); ++j) buf += (j ? "," : "") + header[j];
  buf += '\n';
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < columns.size(); ++j) {
      if (j) buf += ',';
      const int d = j < decimals.size() ? decimals[j] : -1;
      buf += d >= 0 ? fmt::format("{:.{}f}", columns[j][i], d) : FormatDouble(columns[j][i]);
    }
    buf += '\n';
  }
  WriteFileAtomically(path, buf);
}

}  // namespace ugv
