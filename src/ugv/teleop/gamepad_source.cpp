#include "ugv/teleop/gamepad_source.h"

#include <fmt/format.h>
#include <linux/input.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <thread>

#include "ugv/core/error.h"

namespace ugv::teleop {
namespace {

constexpr std::size_t kMaxRecordingBytes = 64u << 20;

// The fields of a line (after "X:"), without a trailing "# comment".
std::vector<std::string> Fields(const std::string& line) {
  std::string body = line.substr(2);
  if (const auto hash = body.find('#'); hash != std::string::npos) body.resize(hash);
  std::istringstream in(body);
  std::vector<std::string> out;
  for (std::string f; in >> f;) out.push_back(f);
  return out;
}

bool ToInt(const std::string& s, int base, int* v) {
  const char* end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, *v, base);
  return r.ec == std::errc() && r.ptr == end;
}

void ParseAxis(const std::vector<std::string>& f, const std::string& at, GamepadDevice* d) {
  int code = 0;
  AbsRange a;
  if (f.size() < 5 || !ToInt(f[0], 16, &code) || code < 0 || code > ABS_MAX ||
      !ToInt(f[1], 10, &a.minimum) || !ToInt(f[2], 10, &a.maximum) || !ToInt(f[3], 10, &a.fuzz) ||
      !ToInt(f[4], 10, &a.flat))
    throw InputError(at + ": expected 'A: CODE(hex) MIN MAX FUZZ FLAT [RES]'");
  if (a.maximum <= a.minimum)
    throw InputError(
        fmt::format("{}: axis {:#x}: max {} is not above min {}", at, code, a.maximum, a.minimum));
  d->axes[code] = a;
  d->initial[code] = (a.minimum + a.maximum) / 2;
}

InputEvent ParseEvent(const std::vector<std::string>& f, const std::string& at) {
  InputEvent e;
  std::size_t used = 0;
  bool ok = f.size() == 4;
  if (ok) {
    try {
      e.time_s = std::stod(f[0], &used);
    } catch (const std::exception&) {
      ok = false;
    }
  }
  ok = ok && used == f[0].size() && std::isfinite(e.time_s) && e.time_s >= 0.0 &&
       ToInt(f[1], 16, &e.type) && ToInt(f[2], 16, &e.code) && ToInt(f[3], 10, &e.value);
  if (!ok) throw InputError(at + ": expected 'E: SECONDS TYPE(hex) CODE(hex) VALUE'");
  return e;
}

}  // namespace

void ParseEvemu(const std::string& text, const std::string& where, GamepadDevice* device,
                std::vector<InputEvent>* events) {
  std::istringstream in(text);
  int number = 0;
  bool named = false;
  for (std::string line; std::getline(in, line);) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const std::string at = fmt::format("{}:{}", where, number);
    if (line.size() < 2 || line[1] != ':')
      throw InputError(fmt::format("{}: expected an evemu line 'N:', 'I:', 'A:', 'E:', ...", at));
    const std::vector<std::string> f = Fields(line);
    switch (line[0]) {
      case 'N': {
        std::string name = line.substr(2);
        name.erase(0, name.find_first_not_of(' '));
        device->id.name = name;
        named = true;
        break;
      }
      case 'I': {
        int bus = 0, version = 0;
        if (f.size() != 4 || !ToInt(f[0], 16, &bus) || !ToInt(f[1], 16, &device->id.vendor) ||
            !ToInt(f[2], 16, &device->id.product) || !ToInt(f[3], 16, &version))
          throw InputError(at + ": expected 'I: BUS VENDOR PRODUCT VERSION' (hex)");
        break;
      }
      case 'A':
        ParseAxis(f, at, device);
        break;
      case 'E': {
        const InputEvent e = ParseEvent(f, at);
        if (!events->empty() && e.time_s < events->back().time_s)
          throw InputError(fmt::format("{}: time {} s goes back (previous event at {} s)", at,
                                       e.time_s, events->back().time_s));
        if (e.type == EV_KEY) device->buttons.insert(e.code);
        events->push_back(e);
        break;
      }
      default:
        break;  // bit masks, properties, ...: not needed to replay
    }
  }
  if (!named) throw InputError(where + ": no 'N: NAME' line (not an evemu-record file?)");
}

RecordedEventSource::RecordedEventSource(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the gamepad recording");
  std::ostringstream text;
  text << in.rdbuf();
  if (text.str().size() > kMaxRecordingBytes)
    throw InputError(
        fmt::format("{}: above {} MiB, not a gamepad recording", path, kMaxRecordingBytes >> 20));
  ParseEvemu(text.str(), path, &device_, &events_);
  device_.path = path;
}

ReadStatus RecordedEventSource::Next(double timeout_s, InputEvent* event) {
  if (!started_) {
    started_ = true;
    start_ = Clock::now();
  }
  if (next_ >= events_.size()) return ReadStatus::kRemoved;
  const auto due = start_ + std::chrono::duration_cast<Clock::duration>(
                                std::chrono::duration<double>(events_[next_].time_s));
  const auto limit = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(timeout_s));
  if (due > limit) {
    std::this_thread::sleep_until(limit);
    return ReadStatus::kTimeout;
  }
  std::this_thread::sleep_until(due);
  *event = events_[next_++];
  return ReadStatus::kEvent;
}

std::string RecordedEventSource::removed_reason() const {
  return fmt::format("the recording {} ended", device_.path);
}

}  // namespace ugv::teleop
