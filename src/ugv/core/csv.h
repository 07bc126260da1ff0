#pragma once
// CSV tables with a header row. Cells are kept as text and parsed when a
// column is selected by name, so that only the columns used are checked and
// every error names the file, the line and the column.

#include <string>
#include <vector>

namespace ugv {

/// CSV files above this size are refused before they are read (the table is
/// held in memory as text, several times the file's size).
inline constexpr unsigned long long kMaxCsvFileBytes = 1ull << 30;

class CsvTable {
 public:
  /// Reads a comma-separated file with a header row. Quoted header names and a
  /// trailing comma are accepted. Throws InputError on an empty file, a
  /// missing header, a duplicated column name or a ragged row.
  static CsvTable Read(const std::string& path);

  const std::string& path() const { return path_; }
  const std::vector<std::string>& header() const { return header_; }
  std::size_t rows() const { return rows_.size(); }
  /// The file line (1-based) that data row `row` came from.
  int line(std::size_t row) const { return line_of_row_[row]; }
  bool HasColumn(const std::string& name) const;
  /// Parses a column as finite doubles. Throws InputError for an unknown column
  /// (listing the columns), an empty or non-numeric cell, or NaN/inf.
  std::vector<double> Numbers(const std::string& name) const;
  /// Like Numbers() but stops at the first empty cell; cells after it must be
  /// empty too (a column shorter than the table, e.g. a scalar in row 1).
  std::vector<double> NumbersUntilEmpty(const std::string& name) const;

 private:
  std::size_t Index(const std::string& name) const;
  double Parse(std::size_t row, std::size_t col) const;

  std::string path_;
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
  std::vector<int> line_of_row_;
};

/// Writes columns under a header; values use the shortest round-trip format
/// unless `decimals` >= 0 (then fixed with that many decimals). Writes to a
/// temporary file and renames it, so an existing file is never left half-written.
void WriteCsv(const std::string& path, const std::vector<std::string>& header,
              const std::vector<std::vector<double>>& columns,
              const std::vector<int>& decimals = {});

}  // namespace ugv
