#include "ugv/teleop/pad_link.h"

#include <fmt/format.h>

#include <filesystem>
#include <thread>

#include "ugv/core/error.h"
#include "ugv/teleop/evdev_source.h"

namespace ugv::teleop {

PadLink::PadLink(PadOptions options, Note note) : o_(std::move(options)), note_(std::move(note)) {
  if (!o_.events_file.empty() && !o_.device.empty())
    throw InputError(
        fmt::format("gamepad: a device ({}) and a recorded event stream ({}): give one", o_.device,
                    o_.events_file));
  if (!(o_.rescan_period_s > 0.0))
    throw InputError(fmt::format("gamepad: rescan period {} s: must be > 0", o_.rescan_period_s));
  if (!o_.map_file.empty()) override_ = LoadGamepadMap(o_.map_file);
  if (!o_.events_file.empty()) {
    Open(std::make_unique<RecordedEventSource>(o_.events_file));
  } else if (!o_.device.empty() && std::filesystem::exists(o_.device)) {
    Open(std::make_unique<EvdevSource>(o_.device));
  } else {
    note_(o_.device.empty() ? fmt::format("waiting for a gamepad in {}", o_.input_dir)
                            : fmt::format("waiting for {}", o_.device));
  }
}

void PadLink::Open(std::unique_ptr<EventSource> s) {
  const GamepadDevice& d = s->device();
  map_ = override_ ? *override_ : ChooseGamepadMap(d.id);
  reader_.emplace(d);
  note_(fmt::format("gamepad {} \"{}\" ({:04x}:{:04x}), mapping {} ({})", d.path, d.id.name,
                    d.id.vendor, d.id.product, map_.name, map_.file));
  name_ = d.id.name;
  source_ = std::move(s);
}

void PadLink::Scan() {
  const auto now = std::chrono::steady_clock::now();
  if (now < next_scan_) return;
  next_scan_ = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                         std::chrono::duration<double>(o_.rescan_period_s));
  const std::string path = o_.device.empty() ? FindGamepad(o_.input_dir) : o_.device;
  if (path.empty() || !std::filesystem::exists(path)) return;
  try {
    Open(std::make_unique<EvdevSource>(path));
  } catch (const InputError& e) {
    note_(e.what());  // e.g. not yet readable: the next scan tries again
  }
}

PadFrame PadLink::Poll(double timeout_s) {
  if (!source_) {
    if (!finished_) Scan();
    if (!source_) {
      std::this_thread::sleep_for(std::chrono::duration<double>(timeout_s));
      return {};
    }
  }
  InputEvent e;
  double wait_s = timeout_s;
  for (;;) {
    const ReadStatus st = source_->Next(wait_s, &e);
    if (st == ReadStatus::kTimeout) break;
    if (st == ReadStatus::kRemoved) {
      note_(source_->removed_reason());
      finished_ = !source_->replugable();
      source_.reset();
      reader_.reset();
      ++removals_;
      return {};
    }
    reader_->Apply(e);
    wait_s = 0.0;  // then only what is already there
  }
  return MakeFrame(*reader_, map_);
}

}  // namespace ugv::teleop
