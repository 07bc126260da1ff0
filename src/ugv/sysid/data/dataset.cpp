#include "ugv/sysid/data/dataset.h"

#include <fmt/format.h>
#include <matio.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>

#include "ugv/core/csv.h"
#include "ugv/core/error.h"
#include "ugv/core/files.h"

namespace ugv {

void CheckChannelQuantity(const std::string& q, const std::string& where) {
  if (q.empty()) return;
  for (const char* known : kChannelQuantities)
    if (q == known) return;
  std::string list;
  for (const char* known : kChannelQuantities)
    list += (list.empty() ? "" : ", ") + std::string(known);
  throw InputError(fmt::format("{}: quantity '{}' is not one of: {}", where, q, list));
}

Dataset::Dataset(double sample_time_s, std::vector<Channel> inputs, std::vector<Channel> outputs)
    : sample_time_s_(sample_time_s), inputs_(std::move(inputs)), outputs_(std::move(outputs)) {
  if (!(sample_time_s_ > 0.0) || !std::isfinite(sample_time_s_))
    throw InputError(
        fmt::format("sample time must be a positive number of seconds, got {}", sample_time_s_));
  if (outputs_.empty()) throw InputError("a dataset needs at least one output channel");
}

Eigen::Index Dataset::TotalSamples() const {
  Eigen::Index n = 0;
  for (const auto& e : experiments_) n += e.samples();
  return n;
}

void Dataset::Add(Experiment e) {
  if (e.u.cols() != nu() || e.y.cols() != ny() || e.u.rows() != e.y.rows())
    throw InputError(fmt::format(
        "experiment '{}': {}x{} inputs and {}x{} outputs do not match {} inputs, {} outputs",
        e.name, e.u.rows(), e.u.cols(), e.y.rows(), e.y.cols(), nu(), ny()));
  if (e.y.rows() == 0) throw InputError(fmt::format("experiment '{}' has no samples", e.name));
  if (!e.u.allFinite() || !e.y.allFinite())
    throw InputError(fmt::format("experiment '{}' holds a non-finite value", e.name));
  experiments_.push_back(std::move(e));
}

Dataset Dataset::Trim(Eigen::Index first, Eigen::Index count) const {
  Dataset out(sample_time_s_, inputs_, outputs_);
  for (const auto& e : experiments_) {
    const Eigen::Index a = std::min(first, e.samples());
    const Eigen::Index n = std::min(count, e.samples() - a);
    if (n <= 0) continue;
    Experiment t{e.name, e.u.middleRows(a, n), e.y.middleRows(a, n),
                 e.start_time_s + static_cast<double>(a) * sample_time_s_, e.kind};
    out.Add(std::move(t));
  }
  return out;
}

std::pair<Dataset, Dataset> Dataset::SplitByFraction(double f) const {
  if (!(f > 0.0 && f < 1.0))
    throw InputError(fmt::format("split fraction must be in (0, 1), got {}", f));
  Dataset head(sample_time_s_, inputs_, outputs_), tail(sample_time_s_, inputs_, outputs_);
  for (const auto& e : experiments_) {
    const Eigen::Index k =
        static_cast<Eigen::Index>(std::floor(f * static_cast<double>(e.samples())));
    if (k > 0) head.Add({e.name, e.u.topRows(k), e.y.topRows(k), e.start_time_s, e.kind});
    if (e.samples() - k > 0)
      tail.Add({e.name, e.u.bottomRows(e.samples() - k), e.y.bottomRows(e.samples() - k),
                e.start_time_s + static_cast<double>(k) * sample_time_s_, e.kind});
  }
  return {head, tail};
}

Dataset Dataset::Decimate(int factor) const {
  if (factor < 1) throw InputError(fmt::format("decimation factor must be >= 1, got {}", factor));
  Dataset out(sample_time_s_ * factor, inputs_, outputs_);
  for (const auto& e : experiments_) {
    const Eigen::Index n = e.samples() / factor;
    if (n == 0) continue;
    Experiment d{e.name, Eigen::MatrixXd(n, nu()), Eigen::MatrixXd(n, ny()), e.start_time_s,
                 e.kind};
    for (Eigen::Index i = 0; i < n; ++i) {
      d.u.row(i) = e.u.middleRows(i * factor, factor).colwise().mean();
      d.y.row(i) = e.y.middleRows(i * factor, factor).colwise().mean();
    }
    out.Add(std::move(d));
  }
  return out;
}

Dataset Dataset::SelectExperiments(const std::vector<std::string>& names) const {
  Dataset out(sample_time_s_, inputs_, outputs_);
  for (const auto& name : names) {
    auto it = std::find_if(experiments_.begin(), experiments_.end(),
                           [&](const Experiment& e) { return e.name == name; });
    if (it == experiments_.end()) throw InputError(fmt::format("no experiment named '{}'", name));
    out.Add(*it);
  }
  return out;
}

std::string Dataset::Summary() const {
  std::string s;
  for (const auto& e : experiments_) {
    s += fmt::format("  {:<14} {:>6} samples {:>7.1f} s", e.name, e.samples(),
                     e.samples() * sample_time_s_);
    for (int j = 0; j < ny(); ++j)
      s += fmt::format("  {} [{:.2f}, {:.2f}]", outputs_[j].name, e.y.col(j).minCoeff(),
                       e.y.col(j).maxCoeff());
    s += '\n';
  }
  return s;
}

Experiment ExperimentFromCsv(const std::string& path, const std::vector<std::string>& inputs,
                             const std::vector<std::string>& outputs, double sample_time_s,
                             const std::string& time_column) {
  const CsvTable t = CsvTable::Read(path);
  const auto n = static_cast<Eigen::Index>(t.rows());
  Experiment e;
  e.name = path;
  e.u.resize(n, static_cast<Eigen::Index>(inputs.size()));
  e.y.resize(n, static_cast<Eigen::Index>(outputs.size()));
  for (std::size_t j = 0; j < inputs.size(); ++j)
    e.u.col(static_cast<Eigen::Index>(j)) =
        Eigen::Map<const Eigen::VectorXd>(t.Numbers(inputs[j]).data(), n);
  for (std::size_t j = 0; j < outputs.size(); ++j)
    e.y.col(static_cast<Eigen::Index>(j)) =
        Eigen::Map<const Eigen::VectorXd>(t.Numbers(outputs[j]).data(), n);
  if (!time_column.empty()) {
    const std::vector<double> time = t.Numbers(time_column);
    e.start_time_s = time.front();
    for (std::size_t i = 1; i < time.size(); ++i) {
      const double dt = time[i] - time[i - 1];
      if (!(dt > 0.0))
        throw InputError(fmt::format("{}:{}: column '{}': time is not increasing ({} after {})",
                                     path, t.line(i), time_column, time[i], time[i - 1]));
      if (std::abs(dt - sample_time_s) > 1e-3 * sample_time_s)
        throw InputError(fmt::format(
            "{}:{}: column '{}': irregular sampling: step {} s where the sample time is {} s", path,
            t.line(i), time_column, dt, sample_time_s));
    }
  }
  return e;
}

namespace {

// A MAT 5 / 7 file is a 128-byte header and a sequence of data elements, each
// an 8-byte tag (type, byte count) and its data. matio reads a truncated last
// element without complaint (the missing bytes become zeros), and sizes its
// buffers from the counts inside a matrix (a corrupt one made it ask for 1 GB, and
// a cell's dimensions for 6 GB, from files of a few hundred bytes). So the elements
// are walked first, compressed ones inflated (zlib, as matio does): every element
// and sub-element must fit in its parent, a small data element holds at most 4
// bytes, and a cell or struct cannot have more elements than its bytes can hold.
// MAT 7.3 files are HDF5 (version 0x0200), whose library checks itself.
using ReadAt = std::function<bool(std::uint64_t pos, unsigned char* out, std::size_t n)>;

constexpr std::uint32_t kMiInt32 = 5, kMiMatrix = 14, kMiCompressed = 15;
constexpr std::uint32_t kCellClass = 1, kStructClass = 2, kObjectClass = 3;

struct Mat5Walk {
  const std::string& path;
  bool little;
  std::uint32_t U32(const unsigned char* b) const {
    return little ? std::uint32_t{b[0]} | std::uint32_t{b[1]} << 8 | std::uint32_t{b[2]} << 16 |
                        std::uint32_t{b[3]} << 24
                  : std::uint32_t{b[3]} | std::uint32_t{b[2]} << 8 | std::uint32_t{b[1]} << 16 |
                        std::uint32_t{b[0]} << 24;
  }
  // The position for messages ("byte 136", "byte 40 of the element compressed at byte 128").
  static std::string Where(std::uint64_t pos, const std::string& inside) {
    return inside.empty() ? fmt::format("byte {}", pos) : fmt::format("byte {} of {}", pos, inside);
  }

  // The sub-elements of a matrix in [begin, end).
  void Matrix(const ReadAt& read, std::uint64_t begin, std::uint64_t end, int depth,
              const std::string& inside) const {
    if (depth > 32)
      throw InputError(fmt::format("{}: matrices nested more than 32 deep at {}: corrupt", path,
                                   Where(begin, inside)));
    unsigned char tag[8];
    std::uint32_t cls = 0, field_len = 0;
    long double elements = 1.0L;
    int k = 0;
    for (std::uint64_t p = begin; p < end; ++k) {
      if (p + 8 > end || !read(p, tag, 8))
        throw InputError(fmt::format("{}: corrupt: a sub-element's tag at {} runs past its matrix",
                                     path, Where(p, inside)));
      const std::uint32_t t = U32(tag);
      std::uint32_t n = U32(tag + 4);
      std::uint64_t data = p + 8, next = 0;
      if ((t >> 16) != 0) {  // small data element: type in the low, byte count in the high half
        n = t >> 16;
        if (n > 4)
          throw InputError(
              fmt::format("{}: corrupt: the small data element at {} claims {} bytes (at most 4)",
                          path, Where(p, inside), n));
        data = p + 4;
        next = p + 8;
      } else {
        if (p + 8 + n > end)
          throw InputError(fmt::format(
              "{}: corrupt: the sub-element at {} declares {} bytes, its matrix has {} left", path,
              Where(p, inside), n, end - p - 8));
        next = p + 8 + (std::uint64_t{n} + 7) / 8 * 8;
      }
      unsigned char b[4] = {};
      if (k == 0 && n >= 4 && read(data, b, 4)) cls = U32(b) & 0xFF;  // array flags: the class
      if (k == 1 && (t & 0xFFFF) == kMiInt32) {                       // dimensions
        for (std::uint32_t i = 0; i + 4 <= n && i < 4 * 64; i += 4) {
          if (!read(data + i, b, 4)) break;
          const auto d = static_cast<std::int32_t>(U32(b));
          if (d < 0)
            throw InputError(fmt::format("{}: corrupt: a negative dimension ({}) at {}", path, d,
                                         Where(data + i, inside)));
          elements *= d;
        }
      }
      if (k == 3 && cls == kStructClass && n >= 4 && read(data, b, 4))
        field_len = U32(b);  // field name length
      if (k == 4 && cls == kStructClass && field_len > 0)
        elements *= n / field_len;  // x number of fields
      if ((t & 0xFFFF) == kMiMatrix && (t >> 16) == 0)
        Matrix(read, p + 8, p + 8 + n, depth + 1, inside);
      p = next;
    }
    // Every element of a cell, struct or object is a matrix of its own (8 bytes at least).
    if ((cls == kCellClass || cls == kStructClass || cls == kObjectClass) &&
        elements > static_cast<long double>(end - begin) / 8.0L)
      throw InputError(fmt::format(
          "{}: corrupt: the cell or struct at {} claims {:.0f} elements, more than its {} "
          "bytes can hold",
          path, Where(begin, inside), static_cast<double>(elements), end - begin));
  }
};

void CheckMat5Elements(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  unsigned char header[128];
  if (ec || !in.read(reinterpret_cast<char*>(header), sizeof header)) return;  // matio says why
  const bool little = header[126] == 'I' && header[127] == 'M';
  const bool big = header[126] == 'M' && header[127] == 'I';
  if (!little && !big) return;
  const unsigned version = little ? header[124] | header[125] << 8 : header[125] | header[124] << 8;
  if (version != 0x0100) return;
  const Mat5Walk walk{path, little};
  const ReadAt file = [&](std::uint64_t pos, unsigned char* out, std::size_t n) {
    in.clear();
    return static_cast<bool>(
        in.seekg(static_cast<std::streamoff>(pos)) &&
        in.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(n)));
  };
  std::uint64_t pos = 128;
  unsigned char tag[8];
  while (pos < size) {
    if (pos + 8 > size || !file(pos, tag, 8))
      throw InputError(
          fmt::format("{}: truncated: a data element's tag at byte {} is cut off (file size {})",
                      path, pos, size));
    const std::uint32_t type = walk.U32(tag), bytes = walk.U32(tag + 4);
    std::uint64_t total = 8;
    if ((type >> 16) == 0) {  // not the 4-byte "small data element" form
      total += bytes;
      if (type != kMiCompressed) total = (total + 7) / 8 * 8;
    }
    if ((type >> 16) == 0 && pos + 8 + bytes > size)  // the last element may lack its padding
      throw InputError(fmt::format(
          "{}: truncated: the data element at byte {} declares {} bytes, the file ends after {}",
          path, pos, bytes, size - pos - 8));
    if (type == kMiMatrix) walk.Matrix(file, pos + 8, pos + 8 + bytes, 0, "");
    if (type == kMiCompressed) {
      // Inflate (deflate expands at most 1032:1) and walk the elements inside.
      std::vector<unsigned char> packed(bytes);
      if (bytes > 0 && !file(pos + 8, packed.data(), bytes))
        throw InputError(
            fmt::format("{}: cannot read the compressed element at byte {}", path, pos));
      const std::uint64_t limit =
          std::min<std::uint64_t>(std::uint64_t{bytes} * 1032 + 64, std::uint64_t{1} << 30);
      std::vector<unsigned char> plain;
      z_stream z{};
      if (inflateInit(&z) != Z_OK) throw InputError(fmt::format("{}: zlib cannot start", path));
      z.next_in = packed.data();
      z.avail_in = static_cast<uInt>(packed.size());
      unsigned char chunk[16384];
      int rc = Z_OK;
      while (rc == Z_OK && plain.size() < limit) {
        z.next_out = chunk;
        z.avail_out = sizeof chunk;
        rc = inflate(&z, Z_NO_FLUSH);
        plain.insert(plain.end(), chunk, chunk + (sizeof chunk - z.avail_out));
        if (rc == Z_BUF_ERROR && z.avail_in == 0)
          break;  // input ended before the stream: matio says so
      }
      inflateEnd(&z);
      const std::string inside = fmt::format("the element compressed at byte {}", pos);
      const ReadAt mem = [&plain](std::uint64_t p, unsigned char* out, std::size_t n) {
        if (p + n > plain.size()) return false;
        std::memcpy(out, plain.data() + p, n);
        return true;
      };
      for (std::uint64_t q = 0; q + 8 <= plain.size();) {
        mem(q, tag, 8);
        const std::uint32_t t = walk.U32(tag), n = walk.U32(tag + 4);
        if ((t >> 16) != 0) break;
        if (q + 8 + n > plain.size())
          throw InputError(fmt::format(
              "{}: corrupt: the element at byte {} of {} declares {} bytes, {} are there", path, q,
              inside, n, plain.size() - q - 8));
        if (t == kMiMatrix) walk.Matrix(mem, q + 8, q + 8 + n, 0, inside);
        q += 8 + (std::uint64_t{n} + 7) / 8 * 8;
      }
    }
    pos += total;
  }
}

// A MAT 4 file is a sequence of matrices, each a 20-byte header (type MOPT,
// rows, columns, imaginary flag, name length), the name and the data. matio
// trusts the header's sizes (a corrupt one makes it clear gigabytes), so every
// matrix is checked to fit in the file first.
void CheckMat4Matrices(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) return;
  std::uint64_t pos = 0;
  unsigned char h[20];
  while (pos < size) {
    if (pos + 20 > size && pos == 0) return;  // too short for MAT 4: matio says it is no .mat file
    if (pos + 20 > size || !in.seekg(static_cast<std::streamoff>(pos)) ||
        !in.read(reinterpret_cast<char*>(h), 20))
      throw InputError(fmt::format(
          "{}: truncated: a matrix header at byte {} is cut off (file size {})", path, pos, size));
    auto le = [&](int k) {
      return std::uint32_t{h[k]} | std::uint32_t{h[k + 1]} << 8 | std::uint32_t{h[k + 2]} << 16 |
             std::uint32_t{h[k + 3]} << 24;
    };
    auto be = [&](int k) {
      return std::uint32_t{h[k + 3]} | std::uint32_t{h[k + 2]} << 8 |
             std::uint32_t{h[k + 1]} << 16 | std::uint32_t{h[k]} << 24;
    };
    const bool little = le(0) < 5000;
    auto u32 = [&](int k) { return little ? le(k) : be(k); };
    const std::uint32_t type = u32(0);
    static constexpr std::uint64_t kElementBytes[] = {8, 4, 4, 2, 2, 1};
    const std::uint32_t precision = (type / 10) % 10;
    // MOPT: M machine 0-4, O 0, P precision 0-5, T 0-2 (full, text, sparse).
    const bool valid = type < 5000 && (type / 100) % 10 == 0 && precision <= 5 && type % 10 <= 2;
    if (!valid && pos == 0) return;  // not a MAT 4 file: matio judges
    if (!valid)
      throw InputError(fmt::format("{}: matrix at byte {}: unknown type {}", path, pos, type));
    const std::uint64_t elements = std::uint64_t{u32(4)} * u32(8) * (u32(12) != 0 ? 2 : 1);
    const std::uint64_t total = 20 + std::uint64_t{u32(16)} + elements * kElementBytes[precision];
    if (pos + total > size)
      throw InputError(
          fmt::format("{}: the matrix at byte {} claims {}x{} elements and a {}-byte name, more "
                      "than the {} bytes left: "
                      "corrupt or truncated",
                      path, pos, u32(4), u32(8), u32(16), size - pos));
    pos += total;
  }
}

// The layout of a .mat file: MAT 5/7/7.3 carry "IM"/"MI" at byte 126 (7.3: version
// 0x0200, HDF5 from byte 512), a bare HDF5 file its signature at byte 0, anything else
// is read as MAT 4.
void CheckMatLayout(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char head[520] = {};
  in.read(head, sizeof head);
  const auto got = in.gcount();
  // As matio decides: a MAT header's version says 5 (checked here) or 7.3 (HDF5 after
  // the header, left to its library), whatever else the bytes hold.
  if (got >= 128 &&
      ((head[126] == 'I' && head[127] == 'M') || (head[126] == 'M' && head[127] == 'I'))) {
    CheckMat5Elements(path);
    return;
  }
  static const char kHdf5[] = "\x89HDF\r\n\x1a\n";
  if (got >= 8 && std::equal(kHdf5, kHdf5 + 8, head)) return;
  CheckMat4Matrices(path);
}

struct MatFile {
  explicit MatFile(const std::string& path) {
    CheckInputFile(path, kMaxMatFileBytes, "a .mat file");
    CheckMatLayout(path);
    mat = Mat_Open(path.c_str(), MAT_ACC_RDONLY);
    if (!mat) throw InputError(fmt::format("{}: cannot open as a MATLAB .mat file", path));
  }
  ~MatFile() { Mat_Close(mat); }
  MatFile(const MatFile&) = delete;
  MatFile& operator=(const MatFile&) = delete;
  mat_t* mat = nullptr;
};

// The header of variable `name` first: its dimensions are checked against the
// file's size before anything is allocated (a corrupt header may claim 10^9 rows).
void CheckMatVariableHeader(mat_t* mat, const std::string& path, const std::string& name) {
  matvar_t* info = Mat_VarReadInfo(mat, name.c_str());
  if (!info) {
    std::string names;
    Mat_Rewind(mat);
    while (matvar_t* next = Mat_VarReadNextInfo(mat)) {
      names += (names.empty() ? "" : ", ") + std::string(next->name ? next->name : "?");
      Mat_VarFree(next);
    }
    throw InputError(fmt::format("{}: no variable '{}' (variables: {})", path, name,
                                 names.empty() ? "none" : names));
  }
  std::unique_ptr<matvar_t, void (*)(matvar_t*)> info_guard(info, Mat_VarFree);
  std::size_t elements = 1;
  for (int d = 0; d < info->rank; ++d) {
    const std::size_t dim = info->dims[d];
    if (dim != 0 && elements > std::numeric_limits<std::size_t>::max() / dim)
      throw InputError(
          fmt::format("{}: variable '{}': its dimensions overflow (corrupt header)", path, name));
    elements *= dim;
  }
  const std::size_t element_bytes = std::max<std::size_t>(1, Mat_SizeOfClass(info->class_type));
  std::error_code ec;
  const auto file_bytes = std::filesystem::file_size(path, ec);
  // Deflate cannot compress more than 1032:1, so no valid file holds more.
  constexpr double kMaxCompression = 1032.0;
  const double claimed = static_cast<double>(elements) * static_cast<double>(element_bytes);
  if (!ec && claimed > kMaxCompression * static_cast<double>(file_bytes) + 4096.0)
    throw InputError(fmt::format(
        "{}: variable '{}' claims {} elements ({:.3g} bytes) but the file has {} bytes: corrupt "
        "or truncated header",
        path, name, elements, claimed, file_bytes));
}

// n values from offset on of a numeric variable's data, as doubles; false for a
// class that is not numeric.
bool CopyMatValues(const matvar_t* var, std::size_t offset, std::vector<double>& out) {
  auto copy = [&](const auto* data) {
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = static_cast<double>(data[offset + i]);
    return true;
  };
  switch (var->class_type) {
    case MAT_C_DOUBLE:
      return copy(static_cast<const double*>(var->data));
    case MAT_C_SINGLE:
      return copy(static_cast<const float*>(var->data));
    case MAT_C_INT8:
      return copy(static_cast<const std::int8_t*>(var->data));
    case MAT_C_UINT8:
      return copy(static_cast<const std::uint8_t*>(var->data));
    case MAT_C_INT16:
      return copy(static_cast<const std::int16_t*>(var->data));
    case MAT_C_UINT16:
      return copy(static_cast<const std::uint16_t*>(var->data));
    case MAT_C_INT32:
      return copy(static_cast<const std::int32_t*>(var->data));
    case MAT_C_UINT32:
      return copy(static_cast<const std::uint32_t*>(var->data));
    case MAT_C_INT64:
      return copy(static_cast<const std::int64_t*>(var->data));
    case MAT_C_UINT64:
      return copy(static_cast<const std::uint64_t*>(var->data));
    default:
      return false;
  }
}

std::vector<double> ReadMatColumn(mat_t* mat, const std::string& path, const std::string& spec) {
  std::string name = spec;
  int column = 0;  // 0: the variable must be a vector
  if (const auto colon = spec.rfind(':'); colon != std::string::npos) {
    name = spec.substr(0, colon);
    try {
      column = std::stoi(spec.substr(colon + 1));
    } catch (const std::exception&) {
      throw InputError(
          fmt::format("{}: '{}': column after ':' must be a positive integer", path, spec));
    }
    if (column < 1)
      throw InputError(fmt::format("{}: '{}': column after ':' must be >= 1", path, spec));
  }
  CheckMatVariableHeader(mat, path, name);
  matvar_t* var = Mat_VarRead(mat, name.c_str());
  if (!var)
    throw InputError(
        fmt::format("{}: variable '{}' is listed but its data cannot be read: the file is "
                    "truncated or corrupt",
                    path, name));
  std::unique_ptr<matvar_t, void (*)(matvar_t*)> guard(var, Mat_VarFree);
  if (var->rank != 2 || var->isComplex || var->class_type == MAT_C_CELL ||
      var->class_type == MAT_C_STRUCT || var->class_type == MAT_C_CHAR ||
      var->class_type == MAT_C_SPARSE)
    throw InputError(fmt::format("{}: variable '{}' is not a real numeric 2-D array", path, name));
  const std::size_t rows = var->dims[0], cols = var->dims[1];
  std::size_t n, offset = 0;
  if (column == 0) {
    if (rows != 1 && cols != 1)
      throw InputError(fmt::format("{}: variable '{}' is a {}x{} matrix: name a column as '{}:J'",
                                   path, name, rows, cols, name));
    n = rows * cols;
  } else {
    if (static_cast<std::size_t>(column) > cols)
      throw InputError(fmt::format("{}: variable '{}' has {} columns, asked for column {}", path,
                                   name, cols, column));
    n = rows;
    offset = static_cast<std::size_t>(column - 1) * rows;  // column-major
  }
  std::vector<double> out(n);
  if (!CopyMatValues(var, offset, out))
    throw InputError(fmt::format("{}: variable '{}' has an unsupported numeric class", path, name));
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(out[i]))
      throw InputError(
          fmt::format("{}: variable '{}': element {} is not finite", path, spec, i + 1));
  return out;
}

}  // namespace

Experiment ExperimentFromMat(const std::string& path, const std::vector<std::string>& inputs,
                             const std::vector<std::string>& outputs) {
  MatFile f(path);
  std::vector<std::vector<double>> cols_u, cols_y;
  for (const auto& s : inputs) cols_u.push_back(ReadMatColumn(f.mat, path, s));
  for (const auto& s : outputs) cols_y.push_back(ReadMatColumn(f.mat, path, s));
  const std::size_t n = cols_y.empty() ? 0 : cols_y[0].size();
  auto check = [&](const std::vector<double>& c, const std::string& name) {
    if (c.size() != n)
      throw InputError(fmt::format("{}: variable '{}' has {} samples where '{}' has {}", path, name,
                                   c.size(), outputs[0], n));
  };
  Experiment e;
  e.name = path;
  e.u.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(inputs.size()));
  e.y.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(outputs.size()));
  for (std::size_t j = 0; j < inputs.size(); ++j) {
    check(cols_u[j], inputs[j]);
    e.u.col(static_cast<Eigen::Index>(j)) =
        Eigen::Map<const Eigen::VectorXd>(cols_u[j].data(), static_cast<Eigen::Index>(n));
  }
  for (std::size_t j = 0; j < outputs.size(); ++j) {
    check(cols_y[j], outputs[j]);
    e.y.col(static_cast<Eigen::Index>(j)) =
        Eigen::Map<const Eigen::VectorXd>(cols_y[j].data(), static_cast<Eigen::Index>(n));
  }
  return e;
}

void RejectGrossOutliers(const Dataset& d, const std::string& where,
                         const std::string& clip_setting) {
  auto check = [&](bool is_output, int channel) {
    std::vector<double> v;
    for (const auto& e : d.experiments()) {
      const auto col = (is_output ? e.y : e.u).col(channel);
      v.insert(v.end(), col.data(), col.data() + col.size());
    }
    if (v.size() < 3) return;
    auto median = [](std::vector<double> x) {
      const auto mid = x.begin() + static_cast<std::ptrdiff_t>(x.size() / 2);
      std::nth_element(x.begin(), mid, x.end());
      return *mid;
    };
    const double med = median(v);
    std::vector<double> dev(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) dev[i] = std::abs(v[i] - med);
    const double spread = 1.4826 * median(dev);
    if (!(spread > 0.0)) return;
    const Channel& c = (is_output ? d.outputs() : d.inputs())[static_cast<std::size_t>(channel)];
    for (const auto& e : d.experiments()) {
      const auto col = (is_output ? e.y : e.u).col(channel);
      for (Eigen::Index t = 0; t < col.size(); ++t)
        if (std::abs(col[t] - med) > 1e6 * spread)
          throw InputError(fmt::format(
              "{}: {} '{}', experiment '{}', sample {}: value {:g} is more than 1e6 robust "
              "spreads (1.4826 MAD = {:g}) from the channel's median {:g}: a glitch or a unit "
              "error; remove it or clip it ({} K)",
              where, is_output ? "output" : "input", c.name, e.name, t + 1, col[t], spread, med,
              clip_setting));
    }
  };
  for (int k = 0; k < d.nu(); ++k) check(false, k);
  for (int i = 0; i < d.ny(); ++i) check(true, i);
}

}  // namespace ugv
