#include "ugv/rosbag/bag_reader.h"

#include <fmt/format.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Bool.h>
#include <std_msgs/UInt32.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <vector>

#include "ugv/rosbag/pwm_cmd_msg.h"

namespace ugv::rosbag_io {
namespace {

// The datatype and MD5 of a topic's connections.
struct TopicType {
  std::string datatype, md5;
};

// Joint `side` ("left"/"right") of a JointState: by name, else position `fallback`.
std::size_t JointIndex(const sensor_msgs::JointState& js, const char* side, std::size_t fallback) {
  for (std::size_t i = 0; i < js.name.size(); ++i)
    if (js.name[i].find(side) != std::string::npos) return i;
  return fallback;
}

// The topics read carry small messages (a JointState of a few joints is ~100 bytes): a
// record claiming more is corrupt, and is refused before a buffer is allocated for it.
constexpr std::uint32_t kMaxMessageBytes = 16u << 20;

// A length field of a message that the bytes left in its record cannot hold.
struct CorruptField {
  std::uint32_t offset;
  std::string what;
};

// ROS's deserializers size a vector from its length field before reading it (a
// flipped byte asks for billions of elements). This stream checks every length
// against the bytes left first: an array element takes at least as many bytes as
// its default value serializes to (8 for a float64, 4 for a string), so a message
// never allocates more than its record's size justifies.
class BoundedIStream : public ros::serialization::IStream {
 public:
  BoundedIStream(std::uint8_t* data, std::uint32_t size) : IStream(data, size), begin_(data) {}

  template <class T>
  void next(T& t) {
    ros::serialization::deserialize(*this, t);
  }
  template <class T, class A>
  void next(std::vector<T, A>& v) {
    if (getLength() >= 4) {
      std::uint32_t count = 0;
      std::memcpy(&count, getData(), sizeof count);
      const std::uint64_t each =
          std::max<std::uint64_t>(1, ros::serialization::serializationLength(T()));
      if (count * each > getLength() - 4u)
        throw CorruptField{offset(), fmt::format("an array of {} elements ({} bytes each at "
                                                 "least) cannot fit in the {} bytes left",
                                                 count, each, getLength() - 4u)};
    }
    ros::serialization::deserialize(*this, v);
  }
  // Every fixed-size field and string body is taken through here.
  std::uint8_t* advance(std::uint32_t len) {
    if (len > getLength())
      throw CorruptField{offset(), fmt::format("a field of {} bytes runs past the end ({} bytes "
                                               "left)",
                                               len, getLength())};
    return IStream::advance(len);
  }
  std::uint32_t offset() { return static_cast<std::uint32_t>(getData() - begin_); }

 private:
  std::uint8_t* begin_;
};

template <class Msg>
bool Is(const TopicType& t) {
  return t.md5 == ros::message_traits::MD5Sum<Msg>::value();
}

class Reader {
 public:
  Reader(const std::string& path, const BagTopics& topics) : path_(path), t_(topics) {
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (!std::filesystem::exists(status)) throw BagError(fmt::format("{}: no such bag file", path));
    if (!std::filesystem::is_regular_file(status))
      throw BagError(fmt::format("{}: not a regular file (a ROS 1 bag must be one)", path));
    try {
      bag_.open(path, rosbag::bagmode::Read);
    } catch (const rosbag::BagException& e) {
      throw BagError(fmt::format("{}: not a readable ROS 1 bag ({})", path, e.what()));
    }
  }

  BagContents Read() {
    BagContents out;
    const TopicType pwm_type = Require(t_.pwm, "motor commands");
    if (!Is<rosmsg::PwmCmd>(pwm_type))
      throw BagError(fmt::format(
          "{}: topic {} is {} (MD5 {}), not a PWM_cmd (Header header, float64 PWM_left, "
          "float64 PWM_right)",
          path_, t_.pwm, pwm_type.datatype, pwm_type.md5));
    const TopicType wheel_type = Require(t_.wheels, "wheel speeds");
    out.wheels_are_twist = Is<nav_msgs::Odometry>(wheel_type);
    if (!out.wheels_are_twist && !Is<sensor_msgs::JointState>(wheel_type))
      throw BagError(
          fmt::format("{}: topic {} is {}: wheel speeds must be sensor_msgs/JointState or "
                      "nav_msgs/Odometry",
                      path_, t_.wheels, wheel_type.datatype));
    const std::optional<TopicType> state_type = TypeOf(t_.state), armed_type = TypeOf(t_.armed);
    if (state_type.has_value() != armed_type.has_value())
      throw BagError(
          fmt::format("{}: the bag has {} but not {}: record both (the firmware's state and armed "
                      "flag) or neither",
                      path_, state_type ? t_.state : t_.armed, state_type ? t_.armed : t_.state));
    out.has_state = state_type.has_value();
    if (out.has_state) {
      CheckType<std_msgs::UInt32>(t_.state, *state_type);
      CheckType<std_msgs::Bool>(t_.armed, *armed_type);
    }

    out.topics = {t_.pwm, t_.wheels};
    if (out.has_state) out.topics.insert(out.topics.end(), {t_.state, t_.armed});
    std::uint32_t custom_mode = 0;
    bool armed = false;
    std::size_t index = 0;
    rosbag::View view(bag_, rosbag::TopicQuery(out.topics));
    for (const rosbag::MessageInstance& m : view) {
      ++index;
      const std::string& topic = m.getTopic();
      if (topic == t_.pwm) {
        const auto msg = Decode<rosmsg::PwmCmd>(m, index);
        const double t = Time(m, msg.header.stamp);
        Finite(topic, index, t, {msg.PWM_left, msg.PWM_right});
        out.commands.push_back({t, msg.PWM_left, msg.PWM_right, custom_mode, armed});
      } else if (topic == t_.wheels && !out.wheels_are_twist) {
        const auto js = Decode<sensor_msgs::JointState>(m, index);
        if (js.velocity.size() < 2)
          throw BagError(
              fmt::format("{}: message {} on {}: {} joint velocities, need left and right", path_,
                          index, topic, js.velocity.size()));
        const double t = Time(m, js.header.stamp);
        const double l = js.velocity[JointIndex(js, "left", 0)],
                     r = js.velocity[JointIndex(js, "right", 1)];
        Finite(topic, index, t, {l, r});
        out.wheels.push_back({t, l, r});
      } else if (topic == t_.wheels) {
        const auto odom = Decode<nav_msgs::Odometry>(m, index);
        const double t = Time(m, odom.header.stamp);
        const double v = odom.twist.twist.linear.x, w = odom.twist.twist.angular.z;
        Finite(topic, index, t, {v, w});
        out.wheels.push_back({t, v, w});
      } else if (topic == t_.state) {
        custom_mode = Decode<std_msgs::UInt32>(m, index).data;
      } else if (topic == t_.armed) {
        armed = Decode<std_msgs::Bool>(m, index).data != 0;
      }
    }
    if (out.commands.empty() || out.wheels.empty())
      throw BagError(
          fmt::format("{}: no messages on {}", path_, out.commands.empty() ? t_.pwm : t_.wheels));
    // Header stamps from different publishers need not come in the bag's order.
    if (t_.header_stamps) {
      auto by_time = [](const auto& a, const auto& b) { return a.t_s < b.t_s; };
      std::stable_sort(out.wheels.begin(), out.wheels.end(), by_time);
      std::stable_sort(out.commands.begin(), out.commands.end(), by_time);
    }
    return out;
  }

 private:
  // Message `index` decoded through BoundedIStream from a copy of its record's bytes.
  template <class Msg>
  Msg Decode(const rosbag::MessageInstance& m, std::size_t index) const {
    const std::uint32_t size = m.size();
    const std::string where =
        fmt::format("{}: message {} on {} (bag time {:.3f} s): corrupt message", path_, index,
                    m.getTopic(), m.getTime().toSec());
    if (size > kMaxMessageBytes)
      throw BagError(
          fmt::format("{}: its record claims {} bytes, more than the {} MiB a message "
                      "of this type may have",
                      where, size, kMaxMessageBytes >> 20));
    std::vector<std::uint8_t> bytes(size);
    ros::serialization::OStream raw(bytes.data(), size);
    m.write(raw);
    BoundedIStream in(bytes.data(), size);
    Msg msg;
    try {
      in.next(msg);
    } catch (const CorruptField& c) {
      throw BagError(
          fmt::format("{} at offset {} of its {} bytes: {}", where, c.offset, size, c.what));
    }
    return msg;
  }

  std::optional<TopicType> TypeOf(const std::string& topic) {
    rosbag::View view(bag_, rosbag::TopicQuery(topic));
    std::optional<TopicType> type;
    for (const rosbag::ConnectionInfo* c : view.getConnections()) {
      if (type && type->md5 != c->md5sum)
        throw BagError(fmt::format("{}: topic {} carries two message types ({} and {})", path_,
                                   topic, type->datatype, c->datatype));
      type = TopicType{c->datatype, c->md5sum};
    }
    return type;
  }

  TopicType Require(const std::string& topic, const char* what) {
    const std::optional<TopicType> type = TypeOf(topic);
    if (!type)
      throw BagError(
          fmt::format("{}: no topic {} ({}); the bag has {}", path_, topic, what, TopicList()));
    return *type;
  }

  // "/a (type), /b (type)", sorted: what the bag has, for errors.
  std::string TopicList() {
    rosbag::View all(bag_);
    std::vector<std::string> entries;
    for (const rosbag::ConnectionInfo* c : all.getConnections())
      entries.push_back(fmt::format("{} ({})", c->topic, c->datatype));
    std::sort(entries.begin(), entries.end());
    entries.erase(std::unique(entries.begin(), entries.end()), entries.end());
    std::string out;
    for (const std::string& e : entries) out += (out.empty() ? "" : ", ") + e;
    return out.empty() ? "no topics" : out;
  }

  template <class Msg>
  void CheckType(const std::string& topic, const TopicType& type) const {
    if (!Is<Msg>(type))
      throw BagError(fmt::format("{}: topic {} is {}, expected {}", path_, topic, type.datatype,
                                 ros::message_traits::DataType<Msg>::value()));
  }

  double Time(const rosbag::MessageInstance& m, const ros::Time& stamp) const {
    if (!t_.header_stamps) return m.getTime().toSec();
    if (stamp.isZero())
      throw BagError(fmt::format(
          "{}: a message on {} at bag time {:.3f} s has no header stamp (import with the "
          "bag's times)",
          path_, m.getTopic(), m.getTime().toSec()));
    return stamp.toSec();
  }

  void Finite(const std::string& topic, std::size_t index, double t,
              std::initializer_list<double> values) const {
    for (const double v : values)
      if (!std::isfinite(v))
        throw BagError(fmt::format("{}: message {} on {} (time {:.3f} s): a value is not finite",
                                   path_, index, topic, t));
  }

  std::string path_;
  const BagTopics& t_;
  rosbag::Bag bag_;
};

}  // namespace

BagContents ReadBag(const std::string& path, const BagTopics& topics) {
  try {
    return Reader(path, topics).Read();
  } catch (const rosbag::BagException& e) {
    throw BagError(fmt::format("{}: cannot read the bag: {}", path, e.what()));
  } catch (const ros::Exception& e) {
    throw BagError(fmt::format("{}: cannot decode a message: {}", path, e.what()));
  }
}

}  // namespace ugv::rosbag_io
