#include "ugv/core/json.h"

#include <fmt/format.h>

#include "ugv/core/error.h"
#include "ugv/core/text.h"

namespace ugv {
namespace {

// Thrown by the parser callback on the first container past kMaxJsonDepth.
struct TooDeep {};

// nlohmann's messages quote the offending token ("number overflow parsing '1e999'",
// "last read: '...'"): each quoted part is shortened for the one-line error.
std::string ShortenQuoted(const std::string& message) {
  std::string out;
  std::size_t pos = 0;
  while (pos < message.size()) {
    const std::size_t open = message.find('\'', pos);
    const std::size_t close = open == std::string::npos ? open : message.find('\'', open + 1);
    if (close == std::string::npos) break;
    out += message.substr(pos, open + 1 - pos);
    out += Excerpt(std::string_view(message).substr(open + 1, close - open - 1));
    out += '\'';
    pos = close + 1;
  }
  return out + message.substr(std::min(pos, message.size()));
}

}  // namespace

nlohmann::json ParseJson(std::string_view text, const std::string& where) {
  // The callback sees each container as it opens, with the number of containers around it.
  const auto cap_depth = [&](int depth, nlohmann::json::parse_event_t event, nlohmann::json&) {
    if (depth >= kMaxJsonDepth && (event == nlohmann::json::parse_event_t::object_start ||
                                   event == nlohmann::json::parse_event_t::array_start))
      throw TooDeep{};
    return true;
  };
  try {
    return nlohmann::json::parse(text, cap_depth);
  } catch (const TooDeep&) {
    throw InputError(
        fmt::format("{}: arrays and objects nest more than {} levels deep", where, kMaxJsonDepth));
  } catch (const nlohmann::json::out_of_range& e) {
    throw InputError(
        fmt::format("{}: a number is not a finite number ({})", where, ShortenQuoted(e.what())));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: not valid JSON: {}", where, ShortenQuoted(e.what())));
  }
}

const nlohmann::json& JsonField(const nlohmann::json& j, const std::string& key,
                                const std::string& where) {
  if (!j.is_object() || !j.contains(key))
    throw InputError(fmt::format("{}: missing field '{}'", where, key));
  return j.at(key);
}

double JsonNumber(const nlohmann::json& j, const std::string& key, const std::string& where) {
  const auto& v = JsonField(j, key, where);
  if (!v.is_number()) throw InputError(fmt::format("{}.{}: must be a number", where, key));
  return v.get<double>();
}

Eigen::VectorXd JsonVector(const nlohmann::json& j, const std::string& where,
                           Eigen::Index expected_size) {
  if (!j.is_array()) throw InputError(fmt::format("{}: must be an array of numbers", where));
  Eigen::VectorXd v(static_cast<Eigen::Index>(j.size()));
  for (std::size_t i = 0; i < j.size(); ++i) {
    if (!j[i].is_number()) throw InputError(fmt::format("{}[{}]: must be a number", where, i));
    v(static_cast<Eigen::Index>(i)) = j[i].get<double>();
  }
  if (expected_size >= 0 && v.size() != expected_size)
    throw InputError(
        fmt::format("{}: expected {} numbers, got {}", where, expected_size, v.size()));
  return v;
}

Eigen::MatrixXd JsonMatrix(const nlohmann::json& j, const std::string& where) {
  if (!j.is_array() || j.empty())
    throw InputError(fmt::format("{}: must be a non-empty array of rows", where));
  const Eigen::VectorXd first = JsonVector(j[0], where + "[0]");
  Eigen::MatrixXd m(static_cast<Eigen::Index>(j.size()), first.size());
  for (std::size_t r = 0; r < j.size(); ++r)
    m.row(static_cast<Eigen::Index>(r)) =
        JsonVector(j[r], fmt::format("{}[{}]", where, r), first.size()).transpose();
  return m;
}

nlohmann::json ToJson(const Eigen::VectorXd& v) {
  nlohmann::json j = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) j.push_back(v(i));
  return j;
}

nlohmann::json ToJson(const Eigen::MatrixXd& m) {
  nlohmann::json j = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    j.push_back(ToJson(Eigen::VectorXd(m.row(r).transpose())));
  return j;
}

}  // namespace ugv
