// Fuzz target: the MATLAB .mat reader (ExperimentFromMat through matio: v4,
// v5, compressed v5, v7.3 when matio has HDF5). The input is the file; it is
// read as vectors and matrix columns (x, m:1, m:2 as in the seeds), as one
// variable of each class the reader distinguishes, and once with an unknown
// name (which lists the variables).

#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "ugv/sysid/data/dataset.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = ugv::fuzz::WriteScratch("data.mat", data, size);
  ugv::fuzz::Expect("ExperimentFromMat", [&] {
    ugv::ExperimentFromMat(path, {"x", "m:2"}, {"m:1"});
  });
  // One variable of each class the seeds carry (make_corpus.cpp), a column
  // beyond the matrix, and an unknown name.
  // clang-format off
  static const char* const kNames[] = {
      "i8", "u8", "i16", "u16", "i32",  "u32", "i64", "u64",  "f32",
      "z",  "c",  "s",   "cell", "sp", "nan", "m:3", "no_such_variable",
  };
  // clang-format on
  for (const char* name : kNames) {
    ugv::fuzz::Expect("ExperimentFromMat", [&] { ugv::ExperimentFromMat(path, {}, {name}); });
  }
  return 0;
}
