#include "ugv/rosbag/bag_records.h"

#include <fmt/format.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <vector>

#include "ugv/core/error.h"

namespace ugv::rosbag_io {
namespace {

constexpr std::uint64_t kMaxHeaderBytes = 1u << 20;
constexpr std::uint64_t kMaxChunkBytes = 256u << 20;
constexpr char kVersion[] = "#ROSBAG V2.0\n";
constexpr std::uint64_t kVersionBytes = sizeof kVersion - 1;
enum Op : std::uint8_t { kBagHeader = 3, kIndex = 4, kChunk = 5, kChunkInfo = 6 };

std::uint64_t Le(const std::string& bytes, std::size_t at, std::size_t n) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < n && at + i < bytes.size(); ++i)
    v |= std::uint64_t{static_cast<unsigned char>(bytes[at + i])} << (8 * i);
  return v;
}

// One record: where it starts, its header fields, where its data lies.
struct Record {
  std::uint64_t start = 0, data_at = 0, data_len = 0, end = 0;
  std::map<std::string, std::string> fields;
  int op = -1;
  std::uint64_t Field(const char* name) const {
    const auto it = fields.find(name);
    return it == fields.end() ? 0 : Le(it->second, 0, it->second.size());
  }
};

class Walk {
 public:
  Walk(const std::string& path, std::ifstream& in) : path_(path), in_(in) {}

  [[noreturn]] void Fail(std::uint64_t at, const std::string& why) const {
    throw InputError(fmt::format("{}: corrupt bag: the record at byte {} {}", path_, at, why));
  }

  std::string Read(std::uint64_t at, std::uint64_t n) {
    std::string s(static_cast<std::size_t>(n), '\0');
    in_.clear();
    if (!in_.seekg(static_cast<std::streamoff>(at)) ||
        !in_.read(s.data(), static_cast<std::streamsize>(n)))
      Fail(at, "cannot be read");
    return s;
  }

  // The record at `at` of a region ending at `end`, its lengths checked against it;
  // `bytes` is the region when it is in memory (a chunk's data), else the file is read.
  Record Next(std::uint64_t at, std::uint64_t end, const std::string* bytes, std::uint64_t base) {
    auto get = [&](std::uint64_t pos, std::uint64_t n) {
      return bytes ? bytes->substr(static_cast<std::size_t>(pos - base), n) : Read(pos, n);
    };
    Record r;
    r.start = at;
    if (end - at < 4) Fail(at, fmt::format("is cut off ({} bytes left)", end - at));
    const std::uint64_t header_len = Le(get(at, 4), 0, 4);
    if (header_len > kMaxHeaderBytes || header_len + 8 > end - at)
      Fail(at, fmt::format("claims a {}-byte header, more than the {} bytes left", header_len,
                           end - at - 4));
    const std::string header = get(at + 4, header_len);
    for (std::uint64_t p = 0; p < header_len;) {
      const std::uint64_t n = header_len - p < 4 ? ~0ull : Le(header, p, 4);
      if (n > header_len - p - 4)
        Fail(at, fmt::format("has a header field of {} bytes past its header's end", n));
      const std::string field = header.substr(p + 4, n);
      const auto eq = field.find('=');
      if (eq == std::string::npos) Fail(at, "has a header field without '='");
      r.fields[field.substr(0, eq)] = field.substr(eq + 1);
      p += 4 + n;
    }
    r.op = r.fields.count("op") ? static_cast<int>(r.Field("op")) : -1;
    r.data_at = at + 4 + header_len + 4;
    r.data_len = Le(get(at + 4 + header_len, 4), 0, 4);
    if (r.data_len > end - r.data_at)
      Fail(at, fmt::format("claims {} bytes of data, more than the {} bytes left", r.data_len,
                           end - r.data_at));
    r.end = r.data_at + r.data_len;
    return r;
  }

  // The records of an uncompressed chunk tile its data; their starts.
  std::set<std::uint64_t> ChunkRecords(const Record& chunk) {
    const std::string data = Read(chunk.data_at, chunk.data_len);
    std::set<std::uint64_t> starts;
    for (std::uint64_t p = chunk.data_at; p < chunk.end;) {
      const Record r = Next(p, chunk.end, &data, chunk.data_at);
      starts.insert(p - chunk.data_at);
      p = r.end;
    }
    return starts;
  }

  void CheckChunk(const Record& c) {
    const auto compression = c.fields.find("compression");
    const std::uint64_t size = c.Field("size");
    if (size > kMaxChunkBytes)
      Fail(c.start, fmt::format("is a chunk of {} bytes uncompressed, more than {} MiB", size,
                                kMaxChunkBytes >> 20));
    const bool plain = compression != c.fields.end() && compression->second == "none";
    if (plain && size != c.data_len)
      Fail(c.start,
           fmt::format("is an uncompressed chunk of {} bytes holding {}", size, c.data_len));
    last_chunk_ = plain ? ChunkRecords(c) : std::set<std::uint64_t>{};
    last_chunk_plain_ = plain;
  }

  void CheckIndex(const Record& r) {
    const std::uint64_t count = r.Field("count");
    if (count * 12 > r.data_len)
      Fail(r.start, fmt::format("indexes {} messages in {} bytes", count, r.data_len));
    if (!last_chunk_plain_) return;
    const std::string data = Read(r.data_at, count * 12);
    for (std::uint64_t k = 0; k < count; ++k) {
      const std::uint64_t offset = Le(data, k * 12 + 8, 4);
      if (!last_chunk_.count(offset))
        Fail(r.start, fmt::format("indexes a message at offset {} of its chunk, where no "
                                  "record starts",
                                  offset));
    }
  }

 private:
  std::string path_;
  std::ifstream& in_;
  std::set<std::uint64_t> last_chunk_;
  bool last_chunk_plain_ = false;
};

}  // namespace

void CheckBagRecords(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return;  // missing or unreadable: the reader says so
  char head[kVersionBytes] = {};
  in.read(head, kVersionBytes);
  const std::string version(head, static_cast<std::size_t>(in.gcount()));
  // The library reads any first line as a version: only format 2.0 is let through.
  if (version != kVersion)
    throw InputError(fmt::format(
        "{}: not a readable ROS 1 bag (it does not start with \"#ROSBAG V2.0\")", path));
  std::error_code ec;
  const std::uint64_t size = std::filesystem::file_size(path, ec);
  Walk walk(path, in);
  std::vector<Record> records;
  std::map<std::uint64_t, std::size_t> at;  // record start -> index
  for (std::uint64_t p = kVersionBytes; p < size;) {
    Record r = walk.Next(p, size, nullptr, 0);
    if (r.op == kChunk) walk.CheckChunk(r);
    if (r.op == kIndex) walk.CheckIndex(r);
    at[p] = records.size();
    p = r.end;
    records.push_back(std::move(r));
  }
  if (records.empty() || records[0].op != kBagHeader)
    walk.Fail(kVersionBytes, "is not the bag header");
  const Record& header = records[0];
  const std::uint64_t index = header.Field("index_pos");
  if (index == 0) return;  // unindexed: the library refuses it
  const auto first = at.find(index);
  if (first == at.end())
    walk.Fail(header.start, fmt::format("gives index position {}, where no record starts", index));
  if (header.Field("conn_count") + header.Field("chunk_count") > records.size() - first->second)
    walk.Fail(header.start,
              fmt::format("counts {} connections and {} chunks, more than the {} records "
                          "from its index",
                          header.Field("conn_count"), header.Field("chunk_count"),
                          records.size() - first->second));
  for (const Record& r : records) {
    if (r.op != kChunkInfo) continue;
    const auto chunk = at.find(r.Field("chunk_pos"));
    if (chunk == at.end() || records[chunk->second].op != kChunk)
      walk.Fail(r.start, fmt::format("gives chunk position {}, where no chunk starts",
                                     r.Field("chunk_pos")));
  }
}

}  // namespace ugv::rosbag_io
