// Fuzz target: the CSV table reader (CsvTable::Read: header, quoting, trailing
// commas, ragged rows) and its column parsers (Numbers, NumbersUntilEmpty), and
// ExperimentFromCsv with the first column as time. The input is the file.

#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "ugv/core/csv.h"
#include "ugv/sysid/data/dataset.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = ugv::fuzz::WriteScratch("table.csv", data, size);
  ugv::CsvTable table;
  if (!ugv::fuzz::Expect("CsvTable::Read", [&] { table = ugv::CsvTable::Read(path); })) return 0;
  for (const auto& name : table.header()) {
    ugv::fuzz::Expect("Numbers", [&] { table.Numbers(name); });
    ugv::fuzz::Expect("NumbersUntilEmpty", [&] { table.NumbersUntilEmpty(name); });
  }
  if (table.header().size() >= 3) {
    const auto& h = table.header();
    ugv::fuzz::Expect("ExperimentFromCsv",
                      [&] { ugv::ExperimentFromCsv(path, {h[1]}, {h[2]}, 0.1, h[0]); });
  }
  return 0;
}
