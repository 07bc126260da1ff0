#pragma once
// Storage logger (docs/firmware.md, "Storage and logger"): sensor and actuation records as CSV
// files in the storage, rotated by size. The sensing and actuation loops push
// fixed-size records into a bounded queue (no allocation, never blocking for
// long); the logging thread formats them and appends whole lines with one
// write per batch, so a kill -9 loses at most the records not yet written and
// every file stays a readable CSV (each line complete, header first).
//
// Files: sensors_NNNN.csv and actuation_NNNN.csv; numbering continues after
// the highest existing index, so earlier runs are kept; at most max_files per
// kind are kept (the oldest are removed). Each file is created new (never
// appended to once closed, nor when another writer made it: a taken name is
// skipped for the next index).

#include <array>
#include <cstdint>
#include <mutex>
#include <string>

#include "ugv/firmware/capacity.h"
#include "ugv/firmware/global_data.h"
#include "ugv/firmware/hal.h"
#include "ugv/firmware/sync.h"

namespace ugv::firmware {

struct LogRecord {
  enum class Kind : std::uint8_t { kSensor, kActuation } kind = Kind::kSensor;
  SensorData sensor;
  ActuationData actuation;
};

/// Bounded multi-producer queue; when full, new records are counted as dropped.
class RecordQueue {
 public:
  static constexpr std::size_t kCapacity = kLogQueueCapacity;
  bool Push(const LogRecord& r);
  /// Moves up to out.size() records into out; returns how many.
  std::size_t Pop(std::span<LogRecord> out);
  std::uint64_t dropped() const;

 private:
  mutable Mutex mutex_;
  std::array<LogRecord, kCapacity> ring_{};
  std::size_t head_ = 0, count_ = 0;
  std::uint64_t dropped_ = 0;
};

struct LoggerOptions {
  std::uint64_t max_file_bytes = 1 << 20;  ///< rotate after this size
  int max_files = 16;                      ///< per kind
};

class StorageLogger {
 public:
  StorageLogger(Storage& storage, LoggerOptions options);
  ~StorageLogger();
  /// Appends the records (formatted) to the current files, rotating as needed.
  bool Write(std::span<const LogRecord> records);
  static const char* SensorHeader();
  static const char* ActuationHeader();
  std::uint64_t records_written() const { return records_; }

 private:
  struct Stream {
    const char* prefix;
    const char* header;
    int handle = -1;
    int index = 0;
    std::uint64_t bytes = 0;
  };
  bool Rotate(Stream& s);
  bool Flush(Stream& s, std::string& buf);

  Storage& storage_;
  LoggerOptions options_;
  Stream sensors_{"sensors_", nullptr};
  Stream actuation_{"actuation_", nullptr};
  std::string sensor_buf_, actuation_buf_;
  std::uint64_t records_ = 0;
};

}  // namespace ugv::firmware
