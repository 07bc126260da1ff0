#include "ugv/firmware/logger.h"

#include <algorithm>
#include <cstdio>
#include <vector>

#include "ugv/sysid/data/firmware_log_format.h"

namespace ugv::firmware {

bool RecordQueue::Push(const LogRecord& r) {
  std::lock_guard lock(mutex_);
  if (count_ == kCapacity) {
    ++dropped_;
    return false;
  }
  ring_[(head_ + count_) % kCapacity] = r;
  ++count_;
  return true;
}

std::size_t RecordQueue::Pop(std::span<LogRecord> out) {
  std::lock_guard lock(mutex_);
  const std::size_t n = std::min(out.size(), count_);
  for (std::size_t i = 0; i < n; ++i) out[i] = ring_[(head_ + i) % kCapacity];
  head_ = (head_ + n) % kCapacity;
  count_ -= n;
  return n;
}

std::uint64_t RecordQueue::dropped() const {
  std::lock_guard lock(mutex_);
  return dropped_;
}

const char* StorageLogger::SensorHeader() { return kFirmwareSensorLogHeader; }
const char* StorageLogger::ActuationHeader() { return kFirmwareActuationLogHeader; }

namespace {

/// Consecutive taken names a rotation skips before it fails.
constexpr int kMaxNameTries = 100;

/// Index N of "<prefix>NNNN.csv", or -1.
int FileIndex(const std::string& name, const char* prefix) {
  const std::string p(prefix);
  if (name.size() != p.size() + 8 || name.compare(0, p.size(), p) != 0 ||
      name.compare(name.size() - 4, 4, ".csv") != 0) {
    return -1;
  }
  int v = 0;
  for (std::size_t i = p.size(); i < p.size() + 4; ++i) {
    if (name[i] < '0' || name[i] > '9') return -1;
    v = v * 10 + (name[i] - '0');
  }
  return v;
}

std::string FileName(const char* prefix, int index) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%s%04d.csv", prefix, index);
  return buf;
}

void AppendSensor(std::string& out, const SensorData& s) {
  char line[512];
  const int n = std::snprintf(
      line, sizeof(line),
      "%.6f,%lld,%lld,%.5f,%.5f,%.6f,%.6f,%.6f,%.5f,%.5f,%.5f,%.4f,%.4f,%.4f,%.6f,%d,%.6f,%.6f,%."
      "6f,%.6f,%.6f\n",
      static_cast<double>(s.time_us) * 1e-6, static_cast<long long>(s.encoders.left_counts),
      static_cast<long long>(s.encoders.right_counts), s.encoders.left_rad_s,
      s.encoders.right_rad_s, s.imu.gyro_rad_s[0], s.imu.gyro_rad_s[1], s.imu.gyro_rad_s[2],
      s.imu.accel_m_s2[0], s.imu.accel_m_s2[1], s.imu.accel_m_s2[2], s.mag.field_ut[0],
      s.mag.field_ut[1], s.mag.field_ut[2], s.mag_heading_rad,
      (s.encoders_ok ? 1 : 0) | (s.imu_ok ? 2 : 0) | (s.mag_ok ? 4 : 0), s.truth.x_m, s.truth.y_m,
      s.truth.psi_rad, s.truth.v_m_s, s.truth.omega_rad_s);
  if (n > 0) out.append(line, static_cast<std::size_t>(std::min<int>(n, sizeof(line) - 1)));
}

void AppendActuation(std::string& out, const ActuationData& a) {
  char line[160];
  const int n = std::snprintf(line, sizeof(line), "%.6f,%.1f,%.1f,%s,%d\n",
                              static_cast<double>(a.time_us) * 1e-6, a.pwm_left_us, a.pwm_right_us,
                              ToString(a.state).data(), a.armed ? 1 : 0);
  if (n > 0) out.append(line, static_cast<std::size_t>(std::min<int>(n, sizeof(line) - 1)));
}

}  // namespace

StorageLogger::StorageLogger(Storage& storage, LoggerOptions options)
    : storage_(storage), options_(options) {
  sensors_.header = SensorHeader();
  actuation_.header = ActuationHeader();
  for (const FileInfo& f : storage_.List()) {
    sensors_.index = std::max(sensors_.index, FileIndex(f.name, sensors_.prefix));
    actuation_.index = std::max(actuation_.index, FileIndex(f.name, actuation_.prefix));
  }
}

StorageLogger::~StorageLogger() {
  if (sensors_.handle >= 0) storage_.Close(sensors_.handle);
  if (actuation_.handle >= 0) storage_.Close(actuation_.handle);
}

bool StorageLogger::Rotate(Stream& s) {
  if (s.handle >= 0) storage_.Close(s.handle);
  // A new file of the next free index: a name taken since (by anyone) is skipped.
  s.handle = Storage::kNameTaken;
  for (int tries = 0; s.handle == Storage::kNameTaken && tries < kMaxNameTries; ++tries)
    s.handle = storage_.CreateNew(FileName(s.prefix, ++s.index));
  if (s.handle < 0) return false;
  const std::string_view h(s.header);
  s.bytes = h.size();
  if (!storage_.Append(s.handle, std::span(h.data(), h.size()))) return false;
  // Keep the newest max_files of this kind.
  std::vector<int> indices;
  for (const FileInfo& f : storage_.List()) {
    const int i = FileIndex(f.name, s.prefix);
    if (i >= 0) indices.push_back(i);
  }
  std::sort(indices.begin(), indices.end());
  const int excess = static_cast<int>(indices.size()) - options_.max_files;
  for (int i = 0; i < excess; ++i)
    storage_.Remove(FileName(s.prefix, indices[static_cast<std::size_t>(i)]));
  return true;
}

bool StorageLogger::Flush(Stream& s, std::string& buf) {
  if (buf.empty()) return true;
  if (s.handle < 0 || s.bytes >= options_.max_file_bytes) {
    if (!Rotate(s)) return false;
  }
  const bool ok = storage_.Append(s.handle, std::span(buf.data(), buf.size()));
  s.bytes += buf.size();
  buf.clear();
  return ok;
}

bool StorageLogger::Write(std::span<const LogRecord> records) {
  bool ok = true;
  for (const LogRecord& r : records) {
    if (r.kind == LogRecord::Kind::kSensor) {
      AppendSensor(sensor_buf_, r.sensor);
      // Rotation happens between lines, never inside one.
      if (sensors_.bytes + sensor_buf_.size() >= options_.max_file_bytes)
        ok &= Flush(sensors_, sensor_buf_);
    } else {
      AppendActuation(actuation_buf_, r.actuation);
      if (actuation_.bytes + actuation_buf_.size() >= options_.max_file_bytes)
        ok &= Flush(actuation_, actuation_buf_);
    }
    ++records_;
  }
  ok &= Flush(sensors_, sensor_buf_);
  ok &= Flush(actuation_, actuation_buf_);
  return ok;
}

}  // namespace ugv::firmware
