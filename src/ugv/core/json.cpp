#include "ugv/core/json.h"

#include <fmt/format.h>

#include "ugv/core/error.h"

namespace ugv {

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
