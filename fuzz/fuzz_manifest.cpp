// Fuzz target: the dataset manifest reader and what it loads
// (LoadManifestData: keys, channels, experiments, roles, preprocessing block;
// then the CSV experiments through ExperimentFromCsv, and the preprocessing).
// Input: dataset.yaml, a NUL byte, a.csv, a NUL byte, b.csv (missing parts are
// empty files), all written to one directory; seeds name a.csv and b.csv.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_util.h"
#include "ugv/sysid/data/manifest.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view rest(reinterpret_cast<const char*>(data), size);
  std::string_view parts[3];
  for (int i = 0; i < 3; ++i) {
    const std::size_t nul = i < 2 ? rest.find('\0') : std::string_view::npos;
    parts[i] = rest.substr(0, nul);
    rest = nul == std::string_view::npos ? std::string_view() : rest.substr(nul + 1);
  }
  ugv::fuzz::WriteScratch("a.csv", parts[1]);
  ugv::fuzz::WriteScratch("b.csv", parts[2]);
  const std::string path = ugv::fuzz::WriteScratch("dataset.yaml", parts[0]);
  ugv::fuzz::Expect("LoadManifestData", [&] { ugv::LoadManifestData(path); });
  return 0;
}
