#include "ugv/teleop/evdev_source.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <libevdev/libevdev.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <vector>

#include "ugv/core/error.h"

namespace ugv::teleop {
namespace {

bool IsGamepad(const libevdev* d) {
  const bool sticks =
      libevdev_has_event_code(d, EV_ABS, ABS_X) && libevdev_has_event_code(d, EV_ABS, ABS_Y);
  const bool buttons = libevdev_has_event_code(d, EV_KEY, BTN_GAMEPAD) ||
                       libevdev_has_event_code(d, EV_KEY, BTN_JOYSTICK) ||
                       libevdev_has_event_code(d, EV_KEY, BTN_START);
  return sticks && buttons;
}

// The N of "eventN" (-1 for other names), for a stable scan order.
int EventNumber(const std::string& name) {
  if (name.rfind("event", 0) != 0 || name.size() == 5) return -1;
  int n = 0;
  for (std::size_t i = 5; i < name.size(); ++i) {
    if (name[i] < '0' || name[i] > '9') return -1;
    n = n * 10 + (name[i] - '0');
  }
  return n;
}

}  // namespace

EvdevSource::EvdevSource(const std::string& path) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0)
    throw InputError(fmt::format("{}: cannot open the gamepad: {}{}", path, std::strerror(errno),
                                 errno == EACCES ? " (add the user to group 'input')" : ""));
  const int rc = libevdev_new_from_fd(fd_, &dev_);
  if (rc < 0) {
    ::close(fd_);
    throw InputError(fmt::format("{}: not an evdev input device: {}", path, std::strerror(-rc)));
  }
  device_.path = path;
  device_.id.name = libevdev_get_name(dev_) ? libevdev_get_name(dev_) : "";
  device_.id.vendor = libevdev_get_id_vendor(dev_);
  device_.id.product = libevdev_get_id_product(dev_);
  for (int code = 0; code <= ABS_MAX; ++code) {
    const input_absinfo* a = libevdev_get_abs_info(dev_, static_cast<unsigned>(code));
    if (a == nullptr) continue;
    device_.axes[code] = {a->minimum, a->maximum, a->fuzz, a->flat};
    device_.initial[code] = a->value;
  }
  for (int code = BTN_MISC; code <= KEY_MAX; ++code)
    if (libevdev_has_event_code(dev_, EV_KEY, static_cast<unsigned>(code)))
      device_.buttons.insert(code);
}

EvdevSource::~EvdevSource() {
  libevdev_free(dev_);
  if (fd_ >= 0) ::close(fd_);
}

ReadStatus EvdevSource::Removed(const std::string& why) {
  if (removed_.empty()) removed_ = fmt::format("{}: {}", device_.path, why);
  return ReadStatus::kRemoved;
}

ReadStatus EvdevSource::Next(double timeout_s, InputEvent* event) {
  if (!removed_.empty()) return ReadStatus::kRemoved;
  for (int attempt = 0; attempt < 2; ++attempt) {
    input_event ev{};
    const unsigned flags = syncing_ ? LIBEVDEV_READ_FLAG_SYNC : LIBEVDEV_READ_FLAG_NORMAL;
    const int rc = libevdev_next_event(dev_, flags, &ev);
    if (rc == LIBEVDEV_READ_STATUS_SYNC) {
      // After SYN_DROPPED: the events that bring the state up to date, then normal reads.
      syncing_ = true;
      if (ev.type == EV_SYN && ev.code == SYN_DROPPED) continue;
    }
    if (rc == LIBEVDEV_READ_STATUS_SUCCESS || rc == LIBEVDEV_READ_STATUS_SYNC) {
      event->time_s =
          static_cast<double>(ev.input_event_sec) + 1e-6 * static_cast<double>(ev.input_event_usec);
      event->type = ev.type;
      event->code = ev.code;
      event->value = ev.value;
      return ReadStatus::kEvent;
    }
    if (rc == -EAGAIN && syncing_) {
      syncing_ = false;
      continue;
    }
    if (rc == -ENODEV) return Removed("the gamepad was removed");
    if (rc != -EAGAIN) return Removed(fmt::format("read error: {}", std::strerror(-rc)));
    if (attempt == 1 || timeout_s <= 0.0) return ReadStatus::kTimeout;
    pollfd p{fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(std::ceil(1e3 * timeout_s)));
    if (ready < 0 && errno != EINTR) return Removed(fmt::format("poll: {}", std::strerror(errno)));
    if (ready > 0 && (p.revents & (POLLERR | POLLHUP | POLLNVAL)) != 0)
      return Removed("the gamepad was removed");
    if (ready <= 0) return ReadStatus::kTimeout;
  }
  return ReadStatus::kTimeout;
}

bool HasGamepadCapabilities(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return false;
  libevdev* d = nullptr;
  const bool pad = libevdev_new_from_fd(fd, &d) == 0 && IsGamepad(d);
  libevdev_free(d);
  ::close(fd);
  return pad;
}

std::string FindGamepad(const std::string& dir) {
  std::vector<std::pair<int, std::string>> nodes;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const int n = EventNumber(e.path().filename().string());
    if (n >= 0) nodes.emplace_back(n, e.path().string());
  }
  std::sort(nodes.begin(), nodes.end());
  for (const auto& node : nodes)
    if (HasGamepadCapabilities(node.second)) return node.second;
  return "";
}

}  // namespace ugv::teleop
