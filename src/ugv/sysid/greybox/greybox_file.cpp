#include "ugv/sysid/greybox/greybox_file.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <set>

#include "ugv/core/error.h"
#include "ugv/sysid/greybox/greybox_fit.h"
#include "ugv/sysid/greybox/greybox_registry.h"
#include "ugv/sysid/model_file.h"
#include "ugv/sysid/narx/nonlinearity.h"

namespace ugv {
namespace {

constexpr int kVersion = 1;  // of the model file (model_file.h)

nlohmann::json Bound(double b) {
  return std::isfinite(b) ? nlohmann::json(b) : nlohmann::json(nullptr);
}

double BoundFromJson(const nlohmann::json& j, const char* key, double infinite,
                     const std::string& where) {
  if (!j.contains(key) || j[key].is_null()) return infinite;
  if (!j[key].is_number())
    throw InputError(fmt::format("{}.{}: must be a number or null (no bound)", where, key));
  return j[key].get<double>();
}

}  // namespace

std::pair<double, double> GreyboxInterval(const GreyboxModel& model, std::size_t k) {
  const auto& est = model.estimate();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (k >= est.std_dev.size() || !std::isfinite(est.std_dev[k])) return {nan, nan};
  const double half = StudentT975(est.degrees_of_freedom) * est.std_dev[k];
  const double v = model.parameters()[k].value;
  return {v - half, v + half};
}

nlohmann::json GreyboxToJson(const GreyboxModel& model, const nlohmann::json& provenance) {
  nlohmann::json j;
  j["format"] = "ugv-sysid-model";
  j["version"] = kVersion;
  j["structure"] = "greybox";
  j["greybox"] = model.structure().name();
  j["sample_time_s"] = model.sample_time_s();
  j["inputs"] = ChannelsToJson(model.inputs());
  j["outputs"] = ChannelsToJson(model.outputs());
  j["substeps"] = model.substeps();
  j["initial_states"] = ToString(model.initial_states());
  if (model.initial_states() == InitialStates::kFixed)
    j["fixed_initial_state"] = ToJson(model.fixed_initial_state());
  nlohmann::json states = nlohmann::json::array();
  for (const auto& s : model.structure().states())
    states.push_back({{"name", s.name}, {"unit", s.unit}});
  j["states"] = states;
  nlohmann::json params = nlohmann::json::array();
  const auto& est = model.estimate();
  for (std::size_t k = 0; k < model.parameters().size(); ++k) {
    const GreyboxParameter& p = model.parameters()[k];
    nlohmann::json e = {{"name", p.name},          {"unit", p.unit},          {"value", p.value},
                        {"lower", Bound(p.lower)}, {"upper", Bound(p.upper)}, {"fixed", p.fixed}};
    if (k < est.std_dev.size() && std::isfinite(est.std_dev[k])) {
      e["std_dev"] = est.std_dev[k];
      const auto [lo, hi] = GreyboxInterval(model, k);
      e["ci95"] = {lo, hi};
    }
    params.push_back(e);
  }
  j["parameters"] = params;
  if (est.estimated) {
    nlohmann::json x0 = nlohmann::json::array();
    for (std::size_t k = 0; k < est.experiments.size() && k < est.initial_states.size(); ++k)
      x0.push_back({{"experiment", est.experiments[k]}, {"state", ToJson(est.initial_states[k])}});
    j["estimate"] = {{"noise_variance", est.noise_variance},
                     {"degrees_of_freedom", est.degrees_of_freedom},
                     {"covariance", est.covariance},
                     {"initial_states", x0}};
  }
  j["provenance"] = provenance;
  return j;
}

GreyboxModel GreyboxFromJson(const nlohmann::json& j, const std::string& where) {
  CheckModelHeader(j, where);
  const auto& name = JsonField(j, "greybox", where);
  if (!name.is_string()) throw InputError(fmt::format("{}.greybox: must be a string", where));
  auto structure = GreyboxStructureNamed(name.get<std::string>(), where + ".greybox");
  const double ts = JsonNumber(j, "sample_time_s", where);
  if (!(ts > 0.0)) throw InputError(fmt::format("{}.sample_time_s: must be > 0", where));
  int substeps = 0;
  if (j.contains("substeps")) {
    if (!j["substeps"].is_number_integer())
      throw InputError(fmt::format("{}.substeps: must be an integer", where));
    substeps = j["substeps"].get<int>();
    if (substeps < 1) throw InputError(fmt::format("{}.substeps: must be >= 1", where));
  }
  GreyboxModel m(structure, ts, ChannelsFromJson(JsonField(j, "inputs", where), where + ".inputs"),
                 ChannelsFromJson(JsonField(j, "outputs", where), where + ".outputs"), substeps);
  if (j.contains("initial_states")) {
    if (!j["initial_states"].is_string())
      throw InputError(fmt::format("{}.initial_states: must be a string", where));
    m.set_initial_states(
        ParseInitialStates(j["initial_states"].get<std::string>(), where + ".initial_states"));
  }
  if (j.contains("fixed_initial_state"))
    m.set_fixed_initial_state(
        JsonVector(j["fixed_initial_state"], where + ".fixed_initial_state", m.nx()));
  const auto& params = JsonField(j, "parameters", where);
  if (!params.is_array()) throw InputError(fmt::format("{}.parameters: must be an array", where));
  std::set<std::string> seen;
  GreyboxEstimate est;
  est.std_dev.assign(m.parameters().size(), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t i = 0; i < params.size(); ++i) {
    const std::string w = fmt::format("{}.parameters[{}]", where, i);
    const auto& pn = JsonField(params[i], "name", w);
    if (!pn.is_string()) throw InputError(fmt::format("{}.name: must be a string", w));
    const std::string pname = pn.get<std::string>();
    if (!seen.insert(pname).second)
      throw InputError(fmt::format("{}: parameter {} is given twice", w, pname));
    const int k = m.IndexOf(pname, w);
    GreyboxParameter& p = m.mutable_parameters()[static_cast<std::size_t>(k)];
    p.value = JsonNumber(params[i], "value", w);
    p.lower = BoundFromJson(params[i], "lower", -std::numeric_limits<double>::infinity(), w);
    p.upper = BoundFromJson(params[i], "upper", std::numeric_limits<double>::infinity(), w);
    if (params[i].contains("fixed")) {
      if (!params[i]["fixed"].is_boolean())
        throw InputError(fmt::format("{}.fixed: must be true or false", w));
      p.fixed = params[i]["fixed"].get<bool>();
    }
    if (params[i].contains("std_dev") && params[i]["std_dev"].is_number()) {
      est.std_dev[static_cast<std::size_t>(k)] = params[i]["std_dev"].get<double>();
      est.estimated = true;
    }
  }
  for (const auto& p : m.parameters())
    if (!seen.count(p.name))
      throw InputError(fmt::format("{}.parameters: parameter {} of {} is missing", where, p.name,
                                   structure->name()));
  m.Validate(where);
  if (j.contains("estimate") && j["estimate"].is_object()) {
    const auto& e = j["estimate"];
    if (e.contains("degrees_of_freedom") && e["degrees_of_freedom"].is_number_integer())
      est.degrees_of_freedom = e["degrees_of_freedom"].get<int>();
    if (e.contains("noise_variance") && e["noise_variance"].is_number())
      est.noise_variance = e["noise_variance"].get<double>();
    if (e.contains("covariance") && e["covariance"].is_string())
      est.covariance = e["covariance"].get<std::string>();
    if (e.contains("initial_states") && e["initial_states"].is_array())
      for (std::size_t i = 0; i < e["initial_states"].size(); ++i) {
        const auto& x = e["initial_states"][i];
        const std::string w = fmt::format("{}.estimate.initial_states[{}]", where, i);
        const auto& ex = JsonField(x, "experiment", w);
        if (!ex.is_string()) throw InputError(fmt::format("{}.experiment: must be a string", w));
        est.experiments.push_back(ex.get<std::string>());
        est.initial_states.push_back(JsonVector(JsonField(x, "state", w), w + ".state", m.nx()));
      }
  }
  m.mutable_estimate() = std::move(est);
  return m;
}

void SaveGreyboxModel(const std::string& path, const GreyboxModel& model,
                      const nlohmann::json& provenance) {
  model.Validate(path);
  WriteModelJson(path, GreyboxToJson(model, provenance));
}

GreyboxModel LoadGreyboxModel(const std::string& path) {
  const nlohmann::json j = ReadModelJson(path);
  const auto& s = JsonField(j, "structure", path);
  if (!s.is_string() || s.get<std::string>() != "greybox")
    throw InputError(fmt::format("{}: not a grey-box model ('structure' is {})", path, s.dump()));
  try {
    return GreyboxFromJson(j, path);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: malformed model file: {}", path, e.what()));
  }
}

std::vector<Eigen::MatrixXd> GreyboxFreeRuns(const GreyboxModel& model, const Dataset& data,
                                             GreyboxStart start) {
  if (data.ny() != model.ny() || data.nu() != model.nu())
    throw InputError(fmt::format("the model has {} inputs and {} outputs, the data {} and {}",
                                 model.nu(), model.ny(), data.nu(), data.ny()));
  std::vector<Eigen::MatrixXd> runs;
  for (const auto& e : data.experiments())
    runs.push_back(start == GreyboxStart::kEstimated && e.samples() > 0
                       ? model.Simulate(e.u, model.FitStartState(e))
                       : model.Simulate(e));
  return runs;
}

DatasetMetrics EvaluateGreybox(const GreyboxModel& model, const Dataset& data, GreyboxStart start) {
  const std::vector<Eigen::MatrixXd> runs = GreyboxFreeRuns(model, data, start);
  // The plant is the free run itself: its held score is the free run's.
  return ScoreRuns(data, runs, runs, &runs, 0, OutputEnvelope::Around(data), model.num_free());
}

std::vector<ResidualSegment> GreyboxResidualSegments(const GreyboxModel& model, const Dataset& data,
                                                     GreyboxStart start) {
  const std::vector<Eigen::MatrixXd> runs = GreyboxFreeRuns(model, data, start);
  std::vector<ResidualSegment> out;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const Experiment& e = data.experiments()[k];
    ResidualSegment s{e.y - runs[k], e.u};
    if (!s.e.allFinite())
      throw InputError(fmt::format("grey-box {}: the free run of experiment '{}' is not finite",
                                   model.structure().name(), e.name));
    out.push_back(std::move(s));
  }
  return out;
}

void CheckGreyboxChannels(const GreyboxModel& model, const Dataset& data, const std::string& where,
                          bool allow_rename, const std::string& rename_hint) {
  CheckChannels(model.inputs(), model.outputs(), data, where, allow_rename, rename_hint);
}

GreyboxPlant::GreyboxPlant(GreyboxModel model) : model_(std::move(model)) {
  CheckPlantChannels(model_.inputs(), model_.outputs());
  p_ = model_.values();
  Reset();
}

void GreyboxPlant::Reset() {
  const Eigen::VectorXd& x0 = model_.fixed_initial_state();
  for (int i = 0; i < model_.nx(); ++i) x_[static_cast<std::size_t>(i)] = x0[i];
}

WheelSpeeds GreyboxPlant::Step(const PwmCommand& cmd) {
  const double u[2] = {cmd.left_us, cmd.right_us};
  std::array<double, kGreyboxMaxStates> y{};
  const GreyboxStructure& s = model_.structure();
  const bool avg = s.output_averaged();
  GreyboxAdvance(s, model_.nx(), 2, model_.substeps(), model_.sample_time_s(), x_.data(), u,
                 p_.data(), x_.data(), avg ? y.data() : nullptr);
  if (!avg) s.Output(x_.data(), u, p_.data(), y.data());
  WheelSpeeds w;
  w.left_rad_s = y[0];
  w.right_rad_s = y[1];
  return w;
}

}  // namespace ugv
