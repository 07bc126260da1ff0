#pragma once
// Model files: a versioned JSON document holding everything needed to
// reproduce a model's predictions (format in docs/identification.md):
//
//   {"format": "ugv-sysid-model", "version": 1, "structure": "arx" | "narx",
//    (or "greybox": a grey-box model, greybox_file.h)
//    "sample_time_s", "inputs": [{name, unit}], "outputs": [...],
//    "orders": {"na": [[..]], "nb": [[..]], "nk": [[..]]},
//    "regressors": [[names of output 1], ...]        (informative),
//    "nonlinearities": [{map of output 1}, ...],
//    "provenance": {...}                            (free: command, data, seed, fits)}
//
// Numbers are written with round-trip precision, so save -> load -> predict
// reproduces the predictions exactly.

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "ugv/model/plant.h"
#include "ugv/sysid/data/dataset.h"
#include "ugv/sysid/narx/narx.h"

namespace ugv {

nlohmann::json ModelToJson(const NarxModel& model,
                           const nlohmann::json& provenance = nlohmann::json::object());
NarxModel ModelFromJson(const nlohmann::json& j, const std::string& where);
/// {"na": [[..]], "nb": [[..]], "nk": [[..]]}, as the model file's "orders".
nlohmann::json OrdersToJson(const NarxOrders& orders);
/// [{"name", "unit"}, ...] of the "inputs" / "outputs" of a model file, and
/// back (throws InputError naming `where` for an empty or malformed list).
nlohmann::json ChannelsToJson(const std::vector<Channel>& channels);
std::vector<Channel> ChannelsFromJson(const nlohmann::json& j, const std::string& where);
/// Throws InputError naming `where` unless "format" is "ugv-sysid-model" and
/// "version" one this build reads (every structure).
void CheckModelHeader(const nlohmann::json& j, const std::string& where);

/// Model files above this size are refused before they are parsed.
inline constexpr unsigned long long kMaxModelFileBytes = 256ull << 20;

/// Writes atomically (temporary file + rename; the temporary is removed on any
/// failure). Throws InputError for an empty path, a directory, or a model
/// holding a non-finite number (named by its field).
void SaveModel(const std::string& path, const NarxModel& model,
               const nlohmann::json& provenance = nlohmann::json::object());
/// Throws InputError naming the file and field for anything malformed,
/// including a non-finite number (1e999) anywhere outside the provenance.
NarxModel LoadModel(const std::string& path);

/// The parsed JSON of a model file of any structure; throws InputError naming
/// the file for a missing, oversized or malformed file or a non-finite number
/// outside the provenance.
nlohmann::json ReadModelJson(const std::string& path);
/// Writes a model's JSON atomically; throws InputError for an empty path or a
/// non-finite number outside the provenance (named by its field).
void WriteModelJson(const std::string& path, const nlohmann::json& content);
/// The "structure" of a model file: "arx", "narx" or "greybox" (greybox_file.h).
std::string ModelFileStructure(const std::string& path);

/// Throws InputError unless `data` has the model's channels: the same number,
/// and, in order, the same names and (where both give one) units. `where`
/// names the model file. With `allow_rename` only the counts must agree; a
/// mismatch otherwise suggests `rename_hint` (how the caller allows it).
void CheckModelChannels(const NarxModel& model, const Dataset& data, const std::string& where,
                        bool allow_rename,
                        const std::string& rename_hint = "allow renaming the channels");

/// CheckModelChannels for a model with the channels `inputs` and `outputs`.
void CheckChannels(const std::vector<Channel>& inputs, const std::vector<Channel>& outputs,
                   const Dataset& data, const std::string& where, bool allow_rename,
                   const std::string& rename_hint = "allow renaming the channels");

/// Throws InputError unless the channels are a plant's: 2 inputs and 2
/// outputs in the order left, right (by the channel names when they say
/// left/right), units us / rad/s where given.
void CheckPlantChannels(const std::vector<Channel>& inputs, const std::vector<Channel>& outputs);

/// An identified 2-input/2-output model (u = PWM_L, PWM_R; y = omega_L, omega_R)
/// as a PlantModel. Step(u) holds u over one sample: u becomes u(t-1) of the
/// returned y(t), and nk = 0 terms read the same held u as u(t).
class ModelPlant final : public PlantModel {
 public:
  explicit ModelPlant(NarxModel model);
  double sample_time_s() const override { return model_.sample_time_s(); }
  void Reset() override;
  WheelSpeeds Step(const PwmCommand& u) override;
  std::string Describe() const override { return model_.Describe(); }
  const NarxModel& model() const { return model_; }

 private:
  NarxModel model_;
  int depth_;                   ///< ring length: max_lag + 1
  int head_ = 0;                ///< slot of the newest committed sample
  std::vector<double> u_hist_;  ///< depth_ x 2
  std::vector<double> y_hist_;  ///< depth_ x 2
  std::vector<double> x_;       ///< regressor scratch
};

/// Makes a new plant at rest on every call.
using PlantModelFactory = std::function<std::unique_ptr<PlantModel>()>;
/// Loads a model file (ARX, NARX or grey-box) once as a plant factory for the
/// simulator. Throws InputError, naming the file, unless the model's
/// channels are a plant's (CheckPlantChannels).
PlantModelFactory LoadPlantModelFactory(const std::string& path);
/// One plant of LoadPlantModelFactory.
std::unique_ptr<PlantModel> LoadPlantModel(const std::string& path);

}  // namespace ugv
