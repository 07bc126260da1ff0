#include "ugv/sysid/model_file.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "ugv/core/error.h"
#include "ugv/core/files.h"
#include "ugv/core/json.h"
#include "ugv/sysid/identify.h"

namespace ugv {
namespace {

constexpr int kVersion = 1;

nlohmann::json OrderJson(const Eigen::MatrixXi& m) {
  nlohmann::json j = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    j.push_back(row);
  }
  return j;
}

Eigen::MatrixXi OrderFromJson(const nlohmann::json& j, const std::string& where) {
  const Eigen::MatrixXd m = JsonMatrix(j, where);
  Eigen::MatrixXi out(m.rows(), m.cols());
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      if (m(r, c) != std::floor(m(r, c)) || m(r, c) < 0 || m(r, c) > 1000)
        throw InputError(
            fmt::format("{}[{}][{}]: order must be an integer in 0 .. 1000", where, r, c));
      out(r, c) = static_cast<int>(m(r, c));
    }
  return out;
}

}  // namespace

std::vector<Channel> ChannelsFromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_array() || j.empty())
    throw InputError(fmt::format("{}: must be a non-empty array of channels", where));
  std::vector<Channel> out;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string w = fmt::format("{}[{}]", where, i);
    const auto& name = JsonField(j[i], "name", w);
    if (!name.is_string()) throw InputError(fmt::format("{}.name: must be a string", w));
    std::string unit;
    if (j[i].contains("unit") && j[i]["unit"].is_string()) unit = j[i]["unit"].get<std::string>();
    std::string quantity;
    if (j[i].contains("quantity")) {
      if (!j[i]["quantity"].is_string())
        throw InputError(fmt::format("{}.quantity: must be a string", w));
      quantity = j[i]["quantity"].get<std::string>();
      CheckChannelQuantity(quantity, w);
    }
    out.push_back({name.get<std::string>(), unit, quantity});
  }
  return out;
}

nlohmann::json ChannelsToJson(const std::vector<Channel>& channels) {
  nlohmann::json arr = nlohmann::json::array();
  for (const auto& c : channels) {
    arr.push_back({{"name", c.name}, {"unit", c.unit}});
    if (!c.quantity.empty()) arr.back()["quantity"] = c.quantity;
  }
  return arr;
}

nlohmann::json OrdersToJson(const NarxOrders& o) {
  return {{"na", OrderJson(o.na)}, {"nb", OrderJson(o.nb)}, {"nk", OrderJson(o.nk)}};
}

nlohmann::json ModelToJson(const NarxModel& model, const nlohmann::json& provenance) {
  nlohmann::json j;
  j["format"] = "ugv-sysid-model";
  j["version"] = kVersion;
  j["structure"] = model.structure() == ModelStructure::kArx ? "arx" : "narx";
  j["sample_time_s"] = model.sample_time_s();
  j["inputs"] = ChannelsToJson(model.inputs());
  j["outputs"] = ChannelsToJson(model.outputs());
  j["orders"] = OrdersToJson(model.orders());
  nlohmann::json regs = nlohmann::json::array(), maps = nlohmann::json::array();
  for (int i = 0; i < model.ny(); ++i) {
    regs.push_back(model.layout().Names(i, model.inputs(), model.outputs()));
    maps.push_back(model.map(i).ToJson());
  }
  j["regressors"] = regs;
  j["nonlinearities"] = maps;
  if (!model.limits().empty())
    j["output_limits"] = {{"lo", ToJson(model.limits().lo)}, {"hi", ToJson(model.limits().hi)}};
  if (!model.envelope().empty())
    j["output_envelope"] = {{"lo", ToJson(model.envelope().lo)},
                            {"hi", ToJson(model.envelope().hi)}};
  j["provenance"] = provenance;
  return j;
}

void CheckModelHeader(const nlohmann::json& j, const std::string& where) {
  const auto& format = JsonField(j, "format", where);
  if (!format.is_string() || format.get<std::string>() != "ugv-sysid-model")
    throw InputError(fmt::format("{}: 'format' must be \"ugv-sysid-model\"", where));
  const auto& version = JsonField(j, "version", where);
  if (!version.is_number_integer() || version.get<int>() != kVersion)
    throw InputError(
        fmt::format("{}: unsupported model file version {} (this build reads version {})", where,
                    version.dump(), kVersion));
}

NarxModel ModelFromJson(const nlohmann::json& j, const std::string& where) {
  CheckModelHeader(j, where);
  const auto& structure = JsonField(j, "structure", where);
  if (structure == "greybox")
    throw InputError(
        fmt::format("{}: is a grey-box model (structure \"greybox\"), not an ARX or "
                    "NARX model (read it with LoadGreyboxModel)",
                    where));
  if (!structure.is_string() || (structure != "arx" && structure != "narx"))
    throw InputError(
        fmt::format("{}: 'structure' must be \"arx\", \"narx\" or \"greybox\"", where));
  const double ts = JsonNumber(j, "sample_time_s", where);
  if (!(ts > 0.0)) throw InputError(fmt::format("{}.sample_time_s: must be > 0", where));
  std::vector<Channel> inputs = ChannelsFromJson(JsonField(j, "inputs", where), where + ".inputs");
  std::vector<Channel> outputs =
      ChannelsFromJson(JsonField(j, "outputs", where), where + ".outputs");
  const auto& o = JsonField(j, "orders", where);
  NarxOrders orders{OrderFromJson(JsonField(o, "na", where + ".orders"), where + ".orders.na"),
                    OrderFromJson(JsonField(o, "nb", where + ".orders"), where + ".orders.nb"),
                    OrderFromJson(JsonField(o, "nk", where + ".orders"), where + ".orders.nk")};
  ValidateOrders(orders, static_cast<int>(outputs.size()), static_cast<int>(inputs.size()));
  const auto& nl = JsonField(j, "nonlinearities", where);
  if (!nl.is_array() || nl.size() != outputs.size())
    throw InputError(
        fmt::format("{}.nonlinearities: must hold one map per output ({})", where, outputs.size()));
  std::vector<std::unique_ptr<Nonlinearity>> maps;
  for (std::size_t i = 0; i < nl.size(); ++i)
    maps.push_back(NonlinearityFromJson(nl[i], fmt::format("{}.nonlinearities[{}]", where, i)));
  const auto ny = static_cast<Eigen::Index>(outputs.size());
  NarxModel model(structure == "arx" ? ModelStructure::kArx : ModelStructure::kNarx, ts,
                  std::move(inputs), std::move(outputs), std::move(orders), std::move(maps));
  // Optional bands [lo, hi] per output.
  auto band = [&](const char* key, Eigen::VectorXd* lo, Eigen::VectorXd* hi) {
    if (!j.contains(key)) return false;
    const std::string w = where + "." + key;
    *lo = JsonVector(JsonField(j[key], "lo", w), w + ".lo", ny);
    *hi = JsonVector(JsonField(j[key], "hi", w), w + ".hi", ny);
    for (Eigen::Index i = 0; i < ny; ++i)
      if (!std::isfinite((*lo)[i]) || !std::isfinite((*hi)[i]) || (*lo)[i] > (*hi)[i])
        throw InputError(
            fmt::format("{}: lo[{}] and hi[{}] must be finite with lo <= hi", w, i, i));
    return true;
  };
  OutputEnvelope env;
  if (band("output_envelope", &env.lo, &env.hi)) model.set_envelope(std::move(env));
  OutputLimits limits;
  if (band("output_limits", &limits.lo, &limits.hi)) model.set_limits(std::move(limits));
  return model;
}

namespace {

// JSON has no NaN or infinity (the library would write null): a model or a
// report holding one is broken and is not written. Names the first such value.
// `skip` is a key of `j` left out (the free-form provenance, whose metrics may be null).
void RejectNonFinite(const nlohmann::json& j, const std::string& where,
                     const char* skip = nullptr) {
  if (j.is_number_float()) {
    if (!std::isfinite(j.get<double>()))
      throw InputError(fmt::format("{}: is not a finite number", where));
  } else if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it)
      if (skip == nullptr || it.key() != skip) RejectNonFinite(it.value(), where + "." + it.key());
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i)
      RejectNonFinite(j[i], fmt::format("{}[{}]", where, i));
  }
}

}  // namespace

void SaveModel(const std::string& path, const NarxModel& model, const nlohmann::json& provenance) {
  WriteModelJson(path, ModelToJson(model, provenance));
}

nlohmann::json ReadModelJson(const std::string& path) {
  const std::optional<std::string> text = ReadInputFile(path, kMaxModelFileBytes, "a model file");
  if (!text) throw InputError(fmt::format("{}: cannot open model file", path));
  const nlohmann::json j = ParseJson(*text, path);
  RejectNonFinite(j, path + ": field model", "provenance");
  return j;
}

void WriteModelJson(const std::string& path, const nlohmann::json& content) {
  if (path.empty()) throw InputError("the model file name is empty");
  RejectNonFinite(content, fmt::format("{}: refusing to write the model: field model", path),
                  "provenance");
  WriteFileAtomically(path, content.dump(1) + "\n");
}

std::string ModelFileStructure(const std::string& path) {
  const nlohmann::json j = ReadModelJson(path);
  const auto& s = JsonField(j, "structure", path);
  if (!s.is_string()) throw InputError(fmt::format("{}: 'structure' must be a string", path));
  return s.get<std::string>();
}

NarxModel LoadModel(const std::string& path) {
  const nlohmann::json j = ReadModelJson(path);
  try {
    return ModelFromJson(j, path);
  } catch (const nlohmann::json::exception& e) {
    // A field of the wrong JSON type deep inside a map.
    throw InputError(fmt::format("{}: malformed model file: {}", path, e.what()));
  }
}

void CheckModelChannels(const NarxModel& model, const Dataset& data, const std::string& where,
                        bool allow_rename, const std::string& rename_hint) {
  CheckChannels(model.inputs(), model.outputs(), data, where, allow_rename, rename_hint);
}

void CheckChannels(const std::vector<Channel>& inputs, const std::vector<Channel>& outputs,
                   const Dataset& data, const std::string& where, bool allow_rename,
                   const std::string& rename_hint) {
  auto names = [](const std::vector<Channel>& c) {
    std::string s;
    for (const auto& x : c)
      s += (s.empty() ? "" : ", ") + x.name + (x.unit.empty() ? "" : " [" + x.unit + "]");
    return "(" + s + ")";
  };
  auto check = [&](const std::vector<Channel>& m, const std::vector<Channel>& d, const char* kind) {
    if (m.size() != d.size())
      throw InputError(fmt::format("{}: the model has {} {}s {}, the data {} {}", where, m.size(),
                                   kind, names(m), d.size(), names(d)));
    if (allow_rename) return;
    for (std::size_t k = 0; k < m.size(); ++k)
      if (m[k].name != d[k].name ||
          (!m[k].unit.empty() && !d[k].unit.empty() && m[k].unit != d[k].unit))
        throw InputError(fmt::format(
            "{}: {} {} of the data is '{}'{} where the model's is '{}'{}: the model's {}s are {}, "
            "the data's {} (give the columns in the model's order, or {})",
            where, kind, k + 1, d[k].name, d[k].unit.empty() ? "" : " [" + d[k].unit + "]",
            m[k].name, m[k].unit.empty() ? "" : " [" + m[k].unit + "]", kind, names(m), names(d),
            rename_hint));
  };
  check(inputs, data.inputs(), "input");
  check(outputs, data.outputs(), "output");
}

// A plant is driven with (left, right) PWM and read as (left, right) wheel speeds:
// a model whose channels say otherwise would silently swap the tracks.
void CheckPlantChannels(const std::vector<Channel>& inputs, const std::vector<Channel>& outputs) {
  if (inputs.size() != 2 || outputs.size() != 2)
    throw InputError(fmt::format(
        "a plant model needs 2 inputs (PWM left/right) and 2 outputs (wheel speeds); this "
        "model has {} and {}",
        inputs.size(), outputs.size()));
  auto side = [](const std::string& name) {
    const bool l = name.find("left") != std::string::npos;
    const bool r = name.find("right") != std::string::npos;
    return l == r ? 0 : (l ? -1 : 1);
  };
  auto check = [&](const std::vector<Channel>& c, const char* kind, const char* unit) {
    if (side(c[0].name) == 1 || side(c[1].name) == -1)
      throw InputError(
          fmt::format("a plant model's {}s must be (left, right); this model's are ({}, {})", kind,
                      c[0].name, c[1].name));
    for (const auto& x : c)
      if (!x.unit.empty() && x.unit != unit)
        throw InputError(fmt::format("a plant model's {}s must be in {}; '{}' is in {}", kind, unit,
                                     x.name, x.unit));
  };
  check(inputs, "input", "us");
  check(outputs, "output", "rad/s");
}

ModelPlant::ModelPlant(NarxModel model) : model_(std::move(model)) {
  CheckPlantChannels(model_.inputs(), model_.outputs());
  depth_ = model_.layout().max_lag() + 1;
  int dim = 0;
  for (int i = 0; i < 2; ++i) dim = std::max(dim, model_.layout().dim(i));
  x_.resize(static_cast<std::size_t>(dim));
  Reset();
}

void ModelPlant::Reset() {
  u_hist_.assign(static_cast<std::size_t>(2 * depth_), 0.0);
  y_hist_.assign(static_cast<std::size_t>(2 * depth_), 0.0);
  head_ = 0;
}

WheelSpeeds ModelPlant::Step(const PwmCommand& cmd) {
  // Commit the held command as u(t-1); y(t) is computed into the next slot.
  u_hist_[static_cast<std::size_t>(2 * head_)] = cmd.left_us;
  u_hist_[static_cast<std::size_t>(2 * head_ + 1)] = cmd.right_us;
  const int now = (head_ + 1) % depth_;  // slot of sample t
  double y_new[2];
  for (int i = 0; i < 2; ++i) {
    const auto& terms = model_.layout().terms(i);
    for (std::size_t c = 0; c < terms.size(); ++c) {
      const auto& term = terms[c];
      if (!term.is_output && term.lag == 0) {
        x_[c] = term.channel == 0 ? cmd.left_us
                                  : cmd.right_us;  // no newer command exists: the held one
        continue;
      }
      const int slot = ((now - term.lag) % depth_ + depth_) % depth_;
      x_[c] =
          (term.is_output ? y_hist_ : u_hist_)[static_cast<std::size_t>(2 * slot + term.channel)];
    }
    y_new[i] = model_.limits().Apply(i, model_.map(i).Evaluate(x_.data()));
  }
  y_hist_[static_cast<std::size_t>(2 * now)] = y_new[0];
  y_hist_[static_cast<std::size_t>(2 * now + 1)] = y_new[1];
  head_ = now;
  WheelSpeeds w;
  w.left_rad_s = y_new[0];
  w.right_rad_s = y_new[1];
  return w;
}

PlantModelFactory LoadPlantModelFactory(const std::string& path) {
  try {
    std::shared_ptr<const IdentifiedModel> model = LoadIdentifiedModel(path);
    model->MakePlant();  // refuses channels that are not a plant's
    return [model]() { return model->MakePlant(); };
  } catch (const InputError& e) {
    const std::string what = e.what();
    if (what.rfind(path, 0) == 0) throw;
    throw InputError(fmt::format("{}: {}", path, what));
  }
}

std::unique_ptr<PlantModel> LoadPlantModel(const std::string& path) {
  return LoadPlantModelFactory(path)();
}

}  // namespace ugv
