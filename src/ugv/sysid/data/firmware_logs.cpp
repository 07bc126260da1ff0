#include "ugv/sysid/data/firmware_logs.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "ugv/core/csv.h"
#include "ugv/core/error.h"
#include "ugv/core/files.h"
#include "ugv/mavlink/system_mode.h"
#include "ugv/sysid/data/firmware_log_format.h"

namespace ugv {
namespace {

namespace fs = std::filesystem;

struct SensorRecord {
  double t_s = 0.0, left_rad_s = 0.0, right_rad_s = 0.0;
  int session = 0;
  double period_s = 0.0;  ///< the encoder speeds are the count differences over (t - period, t]
};
struct ActuationRecord {
  double t_s = 0.0, left_us = 0.0, right_us = 0.0;
  std::string mode;  ///< "" = not driven
  int session = 0;
};

// "<prefix>NNNN.csv" -> NNNN, or -1.
int LogIndex(const std::string& name, const std::string& prefix) {
  if (name.size() != prefix.size() + 8 || name.compare(0, prefix.size(), prefix) != 0 ||
      name.compare(name.size() - 4, 4, ".csv") != 0)
    return -1;
  int v = 0;
  for (std::size_t i = prefix.size(); i < prefix.size() + 4; ++i) {
    if (name[i] < '0' || name[i] > '9') return -1;
    v = v * 10 + (name[i] - '0');
  }
  return v;
}

std::vector<std::string> LogFiles(const std::string& dir, const std::string& prefix) {
  std::vector<std::pair<int, std::string>> found;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    const int index = LogIndex(name, prefix);
    if (index >= 0 && entry.is_regular_file()) found.emplace_back(index, entry.path().string());
  }
  std::sort(found.begin(), found.end());
  std::vector<std::string> out;
  for (auto& f : found) out.push_back(std::move(f.second));
  return out;
}

std::vector<std::string> SplitFields(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    out.push_back(
        line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) return out;
    start = comma + 1;
  }
}

std::optional<double> Number(const std::string& text) {
  double v = 0.0;
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, v);
  if (r.ec != std::errc() || r.ptr != end || !std::isfinite(v)) return std::nullopt;
  return v;
}

// One kind of firmware log: its header line (firmware_log_format.h) and name.
struct LogKind {
  const char* header;  ///< with its newline
  const char* what;    ///< "sensor", "actuation"
};

// The indices of `wanted` among the columns of `header`.
std::vector<int> ColumnsOf(const std::vector<std::string>& header,
                           const std::vector<std::string>& wanted) {
  std::vector<int> columns;
  for (const std::string& w : wanted) {
    const auto it = std::find(header.begin(), header.end(), w);
    if (it == header.end()) throw std::logic_error("firmware log: no column " + w);
    columns.push_back(static_cast<int>(it - header.begin()));
  }
  return columns;
}

// One log file: its header must be the firmware's for `kind`; then each complete line's
// fields of the `wanted` columns. A last line without its newline (the firmware was killed
// mid-write) is skipped and noted.
template <class OnRecord>
void ReadLog(const std::string& path, const LogKind& kind, const std::vector<std::string>& wanted,
             std::vector<std::string>* notes, OnRecord&& on_record) {
  const std::optional<std::string> read = ReadInputFile(path, kMaxCsvFileBytes, "a log file");
  if (!read) throw InputError(fmt::format("{}: cannot read the file", path));
  const std::string& text = *read;
  if (text.empty()) {
    notes->push_back(fmt::format("{}: empty file, skipped", path));
    return;
  }
  std::size_t pos = 0;
  int line_no = 0;
  std::vector<int> columns;
  std::size_t header_fields = 0;
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    ++line_no;
    if (nl == std::string::npos) {
      notes->push_back(fmt::format(
          "{}:{}: last line cut short (the firmware stopped mid-write), skipped", path, line_no));
      return;
    }
    std::string line = text.substr(pos, nl - pos);
    pos = nl + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::vector<std::string> fields = SplitFields(line);
    if (line_no == 1) {
      const std::string_view header(kind.header, std::strlen(kind.header) - 1);  // no newline
      if (line != header)
        throw InputError(fmt::format("{}:1: not a firmware {} log: the header must be '{}'", path,
                                     kind.what, header));
      header_fields = fields.size();
      columns = ColumnsOf(fields, wanted);
      continue;
    }
    if (line.empty()) continue;
    if (fields.size() != header_fields)
      throw InputError(fmt::format("{}:{}: {} fields where the header has {}", path, line_no,
                                   fields.size(), header_fields));
    std::vector<std::string> picked;
    for (const int c : columns) picked.push_back(fields[static_cast<std::size_t>(c)]);
    on_record(picked, line_no);
  }
}

double Field(const std::vector<std::string>& f, std::size_t i, const std::string& path, int line,
             const std::string& column) {
  const auto v = Number(f[i]);
  if (!v)
    throw InputError(
        fmt::format("{}:{}: column '{}': '{}' is not a finite number", path, line, column, f[i]));
  return *v;
}

// Marks a restart of the firmware (time since boot going back) as a new session.
template <class Record>
void AssignSessions(std::vector<Record>& records) {
  int session = 0;
  for (std::size_t i = 0; i < records.size(); ++i) {
    if (i > 0 && records[i].t_s < records[i - 1].t_s) ++session;
    records[i].session = session;
  }
}

// Whether `state` names a state of the firmware's state machine.
bool IsFirmwareState(const std::string& state) {
  for (std::uint8_t m = 0; m < mavlink::kSystemModeCount; ++m)
    if (state == mavlink::SystemModeName(static_cast<mavlink::SystemMode>(m))) return true;
  return false;
}

std::string FirmwareStateNames() {
  std::string names;
  for (std::uint8_t m = 0; m < mavlink::kSystemModeCount; ++m)
    names += fmt::format("{}{}", names.empty() ? "" : ", ",
                         mavlink::SystemModeName(static_cast<mavlink::SystemMode>(m)));
  return names;
}

// What a logged firmware state means for the import: "auto", "manual", or "" (not driven).
std::string DrivenMode(const std::string& state, bool armed) {
  if (!armed) return "";
  if (state == "SYS_RUN_AUTO") return "auto";
  if (state == "SYS_RUN_MANUAL") return "manual";
  return "";
}

void CheckOptions(const FirmwareLogImportOptions& o) {
  if (!(o.sample_time_s > 0.0 && std::isfinite(o.sample_time_s)))
    throw InputError(fmt::format("sample time {} s must be > 0", o.sample_time_s));
  if (!(o.max_gap_s > 0.0 && std::isfinite(o.max_gap_s)))
    throw InputError(fmt::format("maximum gap {} s must be > 0", o.max_gap_s));
  if (!(o.min_duration_s >= 0.0 && std::isfinite(o.min_duration_s)))
    throw InputError(fmt::format("minimum duration {} s must be >= 0", o.min_duration_s));
  if (o.validation_every < 0) throw InputError("validation_every must be >= 0");
}

// The join, resampling, split and roles shared by every source (the records in the
// order they were logged). Adds the experiments and notes to `out`.
void BuildExperiments(std::vector<SensorRecord> sensors, std::vector<ActuationRecord> actuation,
                      const FirmwareLogImportOptions& o, const std::string& source,
                      const std::string& kind_prefix, FirmwareLogImport& out);

}  // namespace

FirmwareLogImport ImportFirmwareLogs(const std::string& dir, const FirmwareLogImportOptions& o) {
  CheckOptions(o);
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw InputError(fmt::format("{}: not a directory (the firmware's storage)", dir));

  FirmwareLogImport out;
  const auto sensor_files = LogFiles(dir, "sensors_");
  const auto actuation_files = LogFiles(dir, "actuation_");
  if (sensor_files.empty() || actuation_files.empty())
    throw InputError(
        fmt::format("{}: no firmware logs (sensors_NNNN.csv and actuation_NNNN.csv)", dir));

  std::vector<SensorRecord> sensors;
  for (const std::string& path : sensor_files) {
    out.files.push_back(fs::path(path).filename().string());
    ReadLog(path, {kFirmwareSensorLogHeader, "sensor"},
            {"time_s", "omega_left_rad_s", "omega_right_rad_s"}, &out.notes,
            [&](const std::vector<std::string>& f, int line) {
              sensors.push_back({Field(f, 0, path, line, "time_s"),
                                 Field(f, 1, path, line, "omega_left_rad_s"),
                                 Field(f, 2, path, line, "omega_right_rad_s")});
            });
  }
  std::vector<ActuationRecord> actuation;
  for (const std::string& path : actuation_files) {
    out.files.push_back(fs::path(path).filename().string());
    ReadLog(
        path, {kFirmwareActuationLogHeader, "actuation"},
        {"time_s", "pwm_left_us", "pwm_right_us", "state", "armed"}, &out.notes,
        [&](const std::vector<std::string>& f, int line) {
          ActuationRecord a;
          a.t_s = Field(f, 0, path, line, "time_s");
          a.left_us = Field(f, 1, path, line, "pwm_left_us");
          a.right_us = Field(f, 2, path, line, "pwm_right_us");
          const double armed = Field(f, 4, path, line, "armed");
          if (armed != 0.0 && armed != 1.0)
            throw InputError(
                fmt::format("{}:{}: column 'armed': '{}' is not 0 or 1", path, line, f[4]));
          if (!IsFirmwareState(f[3]))
            throw InputError(fmt::format("{}:{}: column 'state': '{}' is not a firmware state ({})",
                                         path, line, f[3], FirmwareStateNames()));
          a.mode = DrivenMode(f[3], armed == 1.0);
          actuation.push_back(std::move(a));
        });
  }
  BuildExperiments(std::move(sensors), std::move(actuation), o, dir, "firmware-", out);
  return out;
}

FirmwareLogImport ExperimentsFromRecords(const std::vector<WheelSpeedLogRecord>& wheels,
                                         const std::vector<CommandLogRecord>& commands,
                                         const FirmwareLogImportOptions& o,
                                         const std::string& source,
                                         const std::string& kind_prefix) {
  CheckOptions(o);
  std::vector<SensorRecord> sensors;
  sensors.reserve(wheels.size());
  for (const WheelSpeedLogRecord& w : wheels)
    sensors.push_back({w.t_s, w.left_rad_s, w.right_rad_s});
  std::vector<ActuationRecord> actuation;
  actuation.reserve(commands.size());
  for (const CommandLogRecord& c : commands)
    actuation.push_back({c.t_s, c.left_us, c.right_us, c.mode});
  FirmwareLogImport out;
  BuildExperiments(std::move(sensors), std::move(actuation), o, source, kind_prefix, out);
  return out;
}

namespace {

constexpr double kTimeEps = 1e-7;

// Each logged encoder speed is the count difference over its own period, from the
// previous record on (the first of a session: the log's usual period).
void SetSensorPeriods(std::vector<SensorRecord>& sensors, double ts) {
  std::vector<double> steps;
  for (std::size_t k = 1; k < sensors.size(); ++k)
    if (sensors[k].session == sensors[k - 1].session && sensors[k].t_s > sensors[k - 1].t_s)
      steps.push_back(sensors[k].t_s - sensors[k - 1].t_s);
  double log_period_s = ts;
  if (!steps.empty()) {
    std::nth_element(steps.begin(), steps.begin() + static_cast<long>(steps.size() / 2),
                     steps.end());
    log_period_s = steps[steps.size() / 2];
  }
  for (std::size_t k = 0; k < sensors.size(); ++k) {
    const bool follows = k > 0 && sensors[k].session == sensors[k - 1].session;
    sensors[k].period_s = follows ? sensors[k].t_s - sensors[k - 1].t_s : log_period_s;
  }
}

// Cuts the driven stretches of the actuation log into experiments at the
// sample time, with the wheel speeds of the sensor log over each sample.
class StretchSplitter {
 public:
  StretchSplitter(const std::vector<SensorRecord>& sensors,
                  const std::vector<ActuationRecord>& actuation, const FirmwareLogImportOptions& o,
                  const std::string& kind_prefix, FirmwareLogImport& out)
      : sensors_(sensors), actuation_(actuation), o_(o), kind_prefix_(kind_prefix), out_(out) {}

  // The rows of one driven stretch [a_first, a_last] of the actuation records.
  void Emit(std::size_t a_first, std::size_t a_last);

 private:
  void Close(FirmwareExperiment& e, const std::string& mode, double at_s);
  // Wheel speeds over (t - ts, t]: each record weighted by the part of its own period
  // inside the interval, so a stalled sensor loop (one record covering a longer period)
  // still gives the count difference over the interval. Records whose period is longer
  // than max_gap_s are a gap. Returns the time covered.
  double MeanSpeeds(std::size_t s, int session, double t, double* left, double* right) const;

  const std::vector<SensorRecord>& sensors_;
  const std::vector<ActuationRecord>& actuation_;
  const FirmwareLogImportOptions& o_;
  const std::string& kind_prefix_;
  FirmwareLogImport& out_;
  int count_ = 0;  ///< experiments kept, numbered in time order
  std::size_t sensor_begin_ = 0;
};

void StretchSplitter::Close(FirmwareExperiment& e, const std::string& mode, double at_s) {
  const double duration = static_cast<double>(e.time_s.size()) * o_.sample_time_s;
  if (!e.time_s.empty() && duration + kTimeEps >= o_.min_duration_s) {
    e.name = fmt::format("{}_{:02d}", mode, ++count_);
    e.mode = mode;
    e.kind = kind_prefix_ + mode;
    out_.experiments.push_back(std::move(e));
  } else if (!e.time_s.empty()) {
    out_.notes.push_back(fmt::format(
        "{} stretch at firmware time {:.3f} s: {:.1f} s < the minimum {:.1f} s, left out", mode,
        at_s, duration, o_.min_duration_s));
  }
  e = FirmwareExperiment{};
}

double StretchSplitter::MeanSpeeds(std::size_t s, int session, double t, double* left,
                                   double* right) const {
  const double ts = o_.sample_time_s;
  double sum_l = 0.0, sum_r = 0.0, covered = 0.0;
  for (std::size_t j = s; j < sensors_.size() && sensors_[j].session == session &&
                          sensors_[j].t_s - sensors_[j].period_s < t - kTimeEps;
       ++j) {
    if (sensors_[j].period_s > o_.max_gap_s) continue;
    const double overlap =
        std::min(sensors_[j].t_s, t) - std::max(sensors_[j].t_s - sensors_[j].period_s, t - ts);
    if (overlap <= 0.0) continue;
    sum_l += overlap * sensors_[j].left_rad_s;
    sum_r += overlap * sensors_[j].right_rad_s;
    covered += overlap;
  }
  if (covered > 0.0) {
    *left = sum_l / covered;
    *right = sum_r / covered;
  }
  return covered;
}

void StretchSplitter::Emit(std::size_t a_first, std::size_t a_last) {
  const double ts = o_.sample_time_s, eps = kTimeEps;
  const ActuationRecord& first = actuation_[a_first];
  const std::string mode = first.mode;
  const double t_end = actuation_[a_last].t_s;
  FirmwareExperiment e;
  std::size_t a = a_first;
  while (sensor_begin_ < sensors_.size() && (sensors_[sensor_begin_].session < first.session ||
                                             (sensors_[sensor_begin_].session == first.session &&
                                              sensors_[sensor_begin_].t_s <= first.t_s - ts + eps)))
    ++sensor_begin_;
  std::size_t s = sensor_begin_;
  for (long k = 0;; ++k) {
    const double t = first.t_s + static_cast<double>(k) * ts;
    if (t > t_end + eps) break;
    while (a + 1 <= a_last && actuation_[a + 1].t_s <= t + eps) ++a;
    while (s < sensors_.size() && sensors_[s].session == first.session &&
           sensors_[s].t_s <= t - ts + eps)
      ++s;
    double left = 0.0, right = 0.0;
    if (MeanSpeeds(s, first.session, t, &left, &right) < 0.5 * ts) {
      // A gap in the sensor log: the stretch ends here, a new one starts after it.
      if (!e.time_s.empty())
        out_.notes.push_back(fmt::format("gap in the sensor log at firmware time {:.3f} s", t));
      Close(e, mode, t);
      continue;
    }
    if (e.time_s.empty()) e.time_s.reserve(static_cast<std::size_t>((t_end - t) / ts) + 2);
    e.time_s.push_back(static_cast<double>(e.time_s.size()) * ts);
    e.firmware_time_s.push_back(t);
    e.pwm_left_us.push_back(actuation_[a].left_us);
    e.pwm_right_us.push_back(actuation_[a].right_us);
    e.omega_left_rad_s.push_back(left);
    e.omega_right_rad_s.push_back(right);
  }
  Close(e, mode, t_end);
}

// Roles: the rule, then the overrides by name.
void AssignRoles(const FirmwareLogImportOptions& o, FirmwareLogImport& out) {
  for (std::size_t k = 0; k < out.experiments.size(); ++k) {
    const bool validation =
        o.validation_every > 0 && (k + 1) % static_cast<std::size_t>(o.validation_every) == 0;
    out.experiments[k].role =
        validation ? ExperimentRole::kValidation : ExperimentRole::kEstimation;
  }
  for (const auto& entry : o.roles) {
    const std::string& name = entry.first;
    const ExperimentRole role = entry.second;
    const auto it = std::find_if(out.experiments.begin(), out.experiments.end(),
                                 [&](const FirmwareExperiment& e) { return e.name == name; });
    if (it == out.experiments.end()) {
      std::string names;
      for (const auto& e : out.experiments) names += (names.empty() ? "" : ", ") + e.name;
      throw InputError(
          fmt::format("role for '{}': no such experiment (the import found: {})", name, names));
    }
    it->role = role;
  }
}

void BuildExperiments(std::vector<SensorRecord> sensors, std::vector<ActuationRecord> actuation,
                      const FirmwareLogImportOptions& o, const std::string& source,
                      const std::string& kind_prefix, FirmwareLogImport& out) {
  AssignSessions(sensors);
  AssignSessions(actuation);
  SetSensorPeriods(sensors, o.sample_time_s);
  StretchSplitter splitter(sensors, actuation, o, kind_prefix, out);
  // Driven stretches: same mode, same session, no gap longer than max_gap_s.
  std::size_t i = 0;
  while (i < actuation.size()) {
    if (actuation[i].mode.empty()) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j + 1 < actuation.size() && actuation[j + 1].mode == actuation[i].mode &&
           actuation[j + 1].session == actuation[i].session &&
           actuation[j + 1].t_s - actuation[j].t_s <= o.max_gap_s)
      ++j;
    if (j + 1 < actuation.size() && actuation[j + 1].mode == actuation[i].mode &&
        actuation[j + 1].session == actuation[i].session)
      out.notes.push_back(
          fmt::format("gap of {:.3f} s in the actuation log at firmware time {:.3f} s",
                      actuation[j + 1].t_s - actuation[j].t_s, actuation[j].t_s));
    splitter.Emit(i, j);
    i = j + 1;
  }
  if (out.experiments.empty())
    throw InputError(fmt::format(
        "{}: no driven stretch (armed, SYS_RUN_AUTO or SYS_RUN_MANUAL) of at least {:.1f} s "
        "in the logs",
        source, o.min_duration_s));
  AssignRoles(o, out);
}

}  // namespace

std::string YamlQuoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

void WriteFirmwareDataset(const std::string& dir,
                          const std::vector<FirmwareExperiment>& experiments, double sample_time_s,
                          const std::string& provenance_yaml, bool overwrite) {
  WriteDatasetDir(dir, overwrite, "allow overwriting to replace it", [&](const std::string& to) {
    Manifest m;
    m.sample_time_s = sample_time_s;
    m.time_column = "time_s";
    m.inputs = {{"pwm_left_us", "us"}, {"pwm_right_us", "us"}};
    m.outputs = {{"omega_left_rad_s", "rad/s"}, {"omega_right_rad_s", "rad/s"}};
    for (const FirmwareExperiment& e : experiments) {
      const std::string file = e.name + ".csv";
      WriteCsv((fs::path(to) / file).string(),
               {"time_s", "pwm_left_us", "pwm_right_us", "omega_left_rad_s", "omega_right_rad_s",
                "firmware_time_s"},
               {e.time_s, e.pwm_left_us, e.pwm_right_us, e.omega_left_rad_s, e.omega_right_rad_s,
                e.firmware_time_s},
               {3, 1, 1, 6, 6, 6});
      m.experiments.push_back({e.name, file, e.role, e.kind});
    }
    m.extra_yaml = provenance_yaml;
    return m;
  });
}

void WriteImportedDataset(const std::string& dir, const FirmwareLogImport& import,
                          const FirmwareLogImportOptions& o, const std::string& source,
                          bool overwrite) {
  std::string files;
  for (const std::string& f : import.files) files += (files.empty() ? "" : ", ") + f;
  WriteFirmwareDataset(
      dir, import.experiments, o.sample_time_s,
      fmt::format("import:\n  generator: ugv import firmware-logs\n  source: {}\n  files: [{}]\n"
                  "  max_gap_s: {}\n  min_duration_s: {}\n  validation_every: {}\n",
                  YamlQuoted(source), files, o.max_gap_s, o.min_duration_s, o.validation_every),
      overwrite);
}

}  // namespace ugv
