#pragma once
// The registry of nonlinearity families (docs/identification.md, "Adding a
// nonlinearity"). A family is one NonlinearityKind: its name (the value of
// `ugv identify --nonlinearity` and the model file's "type" tag), its help
// line, how a map of it is read back from a model file, and how the NARX fit
// (fit.h) initialises and sizes it. Everything else (prediction, simulation,
// rescaling, writing) goes through the map's own Nonlinearity interface.
//
// The built-in families are one line each in nonlinearity_kind.cpp, each
// defined in its own files (its header declares the accessor the line calls:
// WaveletNetworkKind() in wavenet.h, ...). An explicit list rather than
// self-registering objects, which a static library drops when nothing
// references them. A program or test adds its own with
// RegisterNonlinearity before it fits or reads models.

#include <Eigen/Core>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ugv/sysid/data/dataset.h"
#include "ugv/sysid/narx/fit.h"
#include "ugv/sysid/narx/nonlinearity.h"
#include "ugv/sysid/narx/refine.h"
#include "ugv/sysid/narx/regressors.h"

namespace ugv {

/// One output's fit problem, on the fit's internally scaled data.
struct OutputFitProblem {
  const Dataset& estimation;      ///< all outputs, scaled
  const RegressorLayout& layout;  ///< of the orders being fitted
  int output = 0;                 ///< the output being fitted
  const RegressionData& data;     ///< BuildRegressors(estimation, layout, output)
  int units = 0;                  ///< the size asked for; -1: to be chosen (families with units)
  const NarxFitOptions& options;  ///< the whole fit's options
  int lm_threads = 1;             ///< Ceres evaluation threads of a Levenberg-Marquardt refinement
  /// Threads for this output's work whose results do not depend on their
  /// number (candidate units, forward selection, the normal-equation refinement).
  int threads = 1;
  std::string what;  ///< "NARX output 'name'", for error messages
};

/// A fitted map of one output, and what the fit reports about it.
struct OutputFit {
  std::unique_ptr<Nonlinearity> map;      ///< refined (or initial when not refined)
  std::unique_ptr<Nonlinearity> initial;  ///< before refinement
  std::vector<Eigen::VectorXd> iterates;  ///< accepted LM iterates, the start first
  RefineResult refine;
  bool refined = false;  ///< whether `refine` describes a refinement of `initial`
};

class NonlinearityKind {
 public:
  virtual ~NonlinearityKind() = default;
  /// The registered name: the value of --nonlinearity and the model-file tag
  /// (Nonlinearity::type() of the maps the family makes).
  virtual std::string name() const = 0;
  /// One line for help texts.
  virtual std::string summary() const = 0;
  /// Reads a map of this family written by its Nonlinearity::ToJson; throws
  /// InputError naming `where` (the file and field) for a malformed one.
  virtual std::unique_ptr<Nonlinearity> FromJson(const nlohmann::json& j,
                                                 const std::string& where) const = 0;

  /// Initialises (and, where the family does, refines by prediction) the map
  /// of `p.output`. Throws InputError for data the map cannot be fitted to.
  virtual OutputFit Fit(const OutputFitProblem& p) const = 0;
  /// Parameters of a map of `units` units on `regressors` regressors (a lower
  /// bound where the fit chooses the structure itself): an output with fewer
  /// usable samples is refused before fitting.
  virtual Eigen::Index ParameterCount(int regressors, int units) const = 0;
  /// Whether the map has a unit count, given (NarxFitOptions::units) or chosen
  /// on held-out data. Families without units get 0 and ignore the option.
  virtual bool has_units() const { return false; }
  /// Whether the fit's scaling (scaling.h) centres the data. Maps that cannot
  /// absorb an offset in their regressors (polynomials) answer false.
  virtual bool centres_data() const { return true; }

  /// The divergence guard (fit.h), when even the initialisation diverges: the
  /// smallest Nonlinearity::Size() worth halving from...
  virtual int smallest_size() const { return 0; }
  /// ... what Size() counts, for its message ("units", "terms") ...
  virtual std::string size_name() const { return "units"; }
  /// ... and the options of a refit with at most half of `largest`: returns
  /// that bound. The refit also asks for largest / 2 units.
  virtual int HalveSize(NarxFitOptions& options, int largest) const {
    (void)options;
    return largest / 2;
  }
};

/// Adds a family; throws InputError for an empty name or one already
/// registered. Register before fitting or reading models (at start-up): the
/// registry is not meant to change while other threads use it.
void RegisterNonlinearity(std::unique_ptr<NonlinearityKind> kind);
/// The registered family of `t` (every NonlinearityType names one).
const NonlinearityKind& KindOf(NonlinearityType t);
/// The registered family called `name`, or nullptr.
const NonlinearityKind* FindNonlinearityKind(std::string_view name);

}  // namespace ugv
