#include "ugv/sysid/ss/ss_model.h"

#include <fmt/format.h>

#include <cmath>

#include "ugv/core/error.h"
#include "ugv/core/json.h"
#include "ugv/sysid/model_file.h"

namespace ugv {

namespace {

constexpr int kVersion = 1;  // of the model file (model_file.h)

void MeanAndScale(const Dataset& data, bool inputs, Eigen::VectorXd* mean, Eigen::VectorXd* scale) {
  const int n = inputs ? data.nu() : data.ny();
  Eigen::VectorXd s = Eigen::VectorXd::Zero(n), s2 = Eigen::VectorXd::Zero(n);
  double count = 0.0;
  for (const Experiment& e : data.experiments()) {
    const Eigen::MatrixXd& m = inputs ? e.u : e.y;
    s += m.colwise().sum().transpose();
    s2 += m.array().square().colwise().sum().matrix().transpose();
    count += static_cast<double>(m.rows());
  }
  *mean = s / std::max(count, 1.0);
  *scale = (s2 / std::max(count, 1.0) - mean->cwiseAbs2()).cwiseMax(0.0).cwiseSqrt();
  for (int i = 0; i < n; ++i)
    if (!((*scale)(i) > 1e-12 * std::max(1.0, std::abs((*mean)(i))))) (*scale)(i) = 1.0;
}

}  // namespace

SsScaling SsScaling::Of(const Dataset& data) {
  SsScaling s;
  MeanAndScale(data, true, &s.u_mean, &s.u_scale);
  MeanAndScale(data, false, &s.y_mean, &s.y_scale);
  return s;
}

SsModel::SsModel(SsNet net, SsScaling scaling, double sample_time_s, std::vector<Channel> inputs,
                 std::vector<Channel> outputs)
    : net_(std::move(net)),
      scaling_(std::move(scaling)),
      ts_(sample_time_s),
      inputs_(std::move(inputs)),
      outputs_(std::move(outputs)) {}

Eigen::MatrixXd SsModel::NormaliseU(const Eigen::MatrixXd& u) const {
  return ((u.rowwise() - scaling_.u_mean.transpose()).array().rowwise() /
          scaling_.u_scale.transpose().array())
      .matrix();
}

Eigen::MatrixXd SsModel::NormaliseY(const Eigen::MatrixXd& y) const {
  return ((y.rowwise() - scaling_.y_mean.transpose()).array().rowwise() /
          scaling_.y_scale.transpose().array())
      .matrix();
}

std::vector<Eigen::MatrixXd> SsModel::SimulateNormalised(
    const std::vector<std::pair<const Eigen::MatrixXd*, const Eigen::MatrixXd*>>& recs,
    const std::vector<Eigen::Index>& starts, Eigen::Index steps) const {
  const SsShape& s = net_.shape();
  const Eigen::Index batch = static_cast<Eigen::Index>(starts.size());
  Eigen::MatrixXd z(s.encoder_inputs(), batch), anchor(s.nx, batch), u(s.nu, batch);
  for (Eigen::Index b = 0; b < batch; ++b)
    net_.EncoderInputAt(*recs[b].first, *recs[b].second, starts[b], z.col(b), anchor.col(b));
  Eigen::MatrixXd x = net_.Encode(z, anchor);
  std::vector<Eigen::MatrixXd> out;
  out.reserve(static_cast<std::size_t>(steps));
  for (Eigen::Index t = 0; t < steps; ++t) {
    out.push_back(net_.Output(x));
    if (t + 1 == steps) break;
    for (Eigen::Index b = 0; b < batch; ++b)
      u.col(b) = recs[b].second->row(starts[b] + t).transpose();
    x = net_.Advance(x, u);
  }
  return out;
}

Eigen::MatrixXd SsModel::Simulate(const Experiment& e) const {
  const Eigen::Index n = e.samples(), w = window();
  Eigen::MatrixXd y = e.y;
  if (n <= w) return y;
  const Eigen::MatrixXd un = NormaliseU(e.u), yn = NormaliseY(e.y);
  const std::vector<Eigen::MatrixXd> run = SimulateNormalised({{&yn, &un}}, {w}, n - w);
  for (Eigen::Index t = 0; t < n - w; ++t)
    y.row(w + t) = (run[static_cast<std::size_t>(t)].col(0).array() * scaling_.y_scale.array() +
                    scaling_.y_mean.array())
                       .transpose();
  return y;
}

std::string SsModel::Describe() const {
  const SsShape& s = net_.shape();
  int positions = 0;
  for (int p : s.position_state) positions += p >= 0;
  return fmt::format("ss {}, {} states, {}/{}/{} units (f/output/encoder), window {}, a = {:.3g}{}",
                     s.time == SsTime::kContinuous ? "continuous" : "discrete", s.nx, s.hidden,
                     s.output_hidden, s.encoder_hidden, s.window, s.step,
                     positions ? fmt::format(", {} position output(s)", positions) : "");
}

// ---- file

nlohmann::json SsModel::ToJson(const nlohmann::json& provenance) const {
  const SsShape& s = net_.shape();
  nlohmann::json j;
  j["format"] = "ugv-sysid-model";
  j["version"] = kVersion;
  j["structure"] = "ss";
  j["sample_time_s"] = ts_;
  j["inputs"] = ChannelsToJson(inputs_);
  j["outputs"] = ChannelsToJson(outputs_);
  nlohmann::json positions = nlohmann::json::array();
  std::vector<double> gains(static_cast<std::size_t>(s.ny), 1.0);
  for (int k = 0; k < s.ny; ++k) {
    positions.push_back(s.position_state[k] >= 0);
    if (k < static_cast<int>(s.priors.velocity_gain.size()))
      gains[static_cast<std::size_t>(k)] = s.priors.velocity_gain[static_cast<std::size_t>(k)];
  }
  j["shape"] = {{"states", s.nx},
                {"hidden", s.hidden},
                {"output_hidden", s.output_hidden},
                {"encoder_hidden", s.encoder_hidden},
                {"window", s.window},
                {"time", s.time == SsTime::kContinuous ? "continuous" : "discrete"},
                {"step", s.step},
                {"position_outputs", positions},
                {"velocity_gain", gains}};
  j["scaling"] = {{"u_mean", ugv::ToJson(scaling_.u_mean)},
                  {"u_scale", ugv::ToJson(scaling_.u_scale)},
                  {"y_mean", ugv::ToJson(scaling_.y_mean)},
                  {"y_scale", ugv::ToJson(scaling_.y_scale)}};
  nlohmann::json blocks;
  const SsParameters& p = net_.params();
  for (const auto& [name, m] : SsParameters::Matrices())
    blocks[name] = ugv::ToJson(
        Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>((p.*m).data(), (p.*m).size())));
  for (const auto& [name, v] : SsParameters::Vectors()) blocks[name] = ugv::ToJson(p.*v);
  j["parameters"] = blocks;
  j["provenance"] = provenance;
  return j;
}

namespace {

int ShapeInt(const nlohmann::json& shape, const char* key, const std::string& where, int min) {
  const nlohmann::json& v = JsonField(shape, key, where);
  if (!v.is_number_integer() || v.get<long long>() < min || v.get<long long>() > 100000)
    throw InputError(fmt::format("{}.{}: must be an integer in [{}, 100000]", where, key, min));
  return v.get<int>();
}

SsShape ShapeFromJson(const nlohmann::json& j, int nu, int ny, const std::string& where) {
  const nlohmann::json& sh = JsonField(j, "shape", where);
  const std::string w = where + ": shape";
  SsShape s;
  s.nx = ShapeInt(sh, "states", w, 1), s.nu = nu, s.ny = ny;
  s.hidden = ShapeInt(sh, "hidden", w, 0);
  s.output_hidden = ShapeInt(sh, "output_hidden", w, 0);
  s.encoder_hidden = ShapeInt(sh, "encoder_hidden", w, 0);
  s.window = ShapeInt(sh, "window", w, 1);
  const nlohmann::json& time = JsonField(sh, "time", w);
  if (time != "continuous" && time != "discrete")
    throw InputError(fmt::format("{}.time: 'continuous' or 'discrete', not {}", w, time.dump()));
  s.time = time == "continuous" ? SsTime::kContinuous : SsTime::kDiscrete;
  s.step = JsonNumber(sh, "step", w);
  if (!(s.step > 0.0)) throw InputError(fmt::format("{}.step: must be positive", w));
  const nlohmann::json& pos = JsonField(sh, "position_outputs", w);
  if (!pos.is_array() || static_cast<int>(pos.size()) != ny)
    throw InputError(fmt::format("{}.position_outputs: an array of {} booleans", w, ny));
  for (const auto& b : pos) {
    if (!b.is_boolean()) throw InputError(fmt::format("{}.position_outputs: booleans", w));
    s.priors.position.push_back(b.get<bool>());
  }
  const Eigen::VectorXd g = JsonVector(JsonField(sh, "velocity_gain", w), w + ".velocity_gain", ny);
  if (!(g.array() > 0.0).all())
    throw InputError(fmt::format("{}.velocity_gain: every value must be positive", w));
  s.priors.velocity_gain.assign(g.data(), g.data() + g.size());
  return s;
}

SsParameters BlocksFromJson(const nlohmann::json& j, const SsParameters& shapes,
                            const std::string& where) {
  const nlohmann::json& blocks = JsonField(j, "parameters", where);
  SsParameters p = shapes;
  const std::string w = where + ": parameters.";
  for (const auto& [name, m] : SsParameters::Matrices()) {
    Eigen::MatrixXd& b = p.*m;
    const Eigen::VectorXd v =
        JsonVector(JsonField(blocks, name, where + ": parameters"), w + name, b.size());
    Eigen::Map<Eigen::VectorXd>(b.data(), b.size()) = v;
  }
  for (const auto& [name, v] : SsParameters::Vectors())
    p.*v = JsonVector(JsonField(blocks, name, where + ": parameters"), w + name, (p.*v).size());
  return p;
}

Eigen::VectorXd ScaleVector(const nlohmann::json& sc, const char* key, int n, bool positive,
                            const std::string& where) {
  Eigen::VectorXd v =
      JsonVector(JsonField(sc, key, where + ": scaling"), where + ": scaling." + key, n);
  if (positive && !(v.array() > 0.0).all())
    throw InputError(fmt::format("{}: scaling.{}: every value must be positive", where, key));
  return v;
}

}  // namespace

SsModel SsModel::FromJson(const nlohmann::json& j, const std::string& where) {
  const double ts = JsonNumber(j, "sample_time_s", where);
  if (!(ts > 0.0)) throw InputError(fmt::format("{}: sample_time_s must be positive", where));
  std::vector<Channel> in = ChannelsFromJson(JsonField(j, "inputs", where), where + ": inputs");
  std::vector<Channel> out = ChannelsFromJson(JsonField(j, "outputs", where), where + ": outputs");
  const int nu = static_cast<int>(in.size()), ny = static_cast<int>(out.size());
  const SsShape shape = ShapeFromJson(j, nu, ny, where);
  const SsNet shapes(shape, 0);  // the blocks' shapes
  SsNet net(shape, BlocksFromJson(j, shapes.params(), where));
  if (net.params().Flatten() != BlocksFromJson(j, shapes.params(), where).Flatten())
    throw InputError(fmt::format(
        "{}: parameters: an entry the structure fixes (a position output's) has another value",
        where));
  const nlohmann::json& sc = JsonField(j, "scaling", where);
  SsScaling s;
  s.u_mean = ScaleVector(sc, "u_mean", nu, false, where);
  s.u_scale = ScaleVector(sc, "u_scale", nu, true, where);
  s.y_mean = ScaleVector(sc, "y_mean", ny, false, where);
  s.y_scale = ScaleVector(sc, "y_scale", ny, true, where);
  return SsModel(std::move(net), std::move(s), ts, std::move(in), std::move(out));
}

// ---- plant

SsPlant::SsPlant(SsModel model) : model_(std::move(model)) {
  CheckPlantChannels(model_.inputs(), model_.outputs());
  Reset();
}

void SsPlant::Reset() {
  const SsShape& s = model_.net().shape();
  const Eigen::MatrixXd un = model_.NormaliseU(Eigen::MatrixXd::Zero(s.window, s.nu));
  const Eigen::MatrixXd yn = model_.NormaliseY(Eigen::MatrixXd::Zero(s.window, s.ny));
  Eigen::VectorXd z(s.encoder_inputs()), anchor(s.nx);
  model_.net().EncoderInputAt(yn, un, s.window, z, anchor);
  x_ = model_.net().Encode(z, anchor);
}

WheelSpeeds SsPlant::Step(const PwmCommand& cmd) {
  Eigen::MatrixXd u(1, 2);
  u << cmd.left_us, cmd.right_us;
  x_ = model_.net().Advance(x_, model_.NormaliseU(u).transpose());
  const Eigen::VectorXd yn = model_.net().Output(x_).col(0);
  const SsScaling& sc = model_.scaling();
  return {yn(0) * sc.y_scale(0) + sc.y_mean(0), yn(1) * sc.y_scale(1) + sc.y_mean(1)};
}

}  // namespace ugv
