#pragma once
// Where identification data comes from on the command line: a dataset
// manifest (experiments by role), or one CSV / .mat file with named input and
// output columns, plus optionally a validation file (which may be the same
// file with other columns, as benchmark files ship both sets).

#include <string>
#include <vector>

#include "ugv/sysid/manifest.h"

namespace ugv {

struct DataSource {
  std::string path;  ///< dataset.yaml, *.csv or *.mat
  std::vector<std::string> inputs;
  std::vector<std::string> outputs;
  double sample_time_s = 0.0;  ///< required for CSV / .mat
  std::string val_path;
  std::vector<std::string> val_inputs;   ///< default: `inputs`
  std::vector<std::string> val_outputs;  ///< default: `outputs`
};

/// Loads estimation and (possibly empty) validation data. Throws InputError
/// naming the flag or file for missing columns, a missing sample time, or
/// flags that do not apply.
RoleSplit LoadDataSource(const DataSource& src);

}  // namespace ugv
