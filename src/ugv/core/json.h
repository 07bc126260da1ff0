#pragma once
// Reading and writing model files and reports: JSON fields and Eigen vectors
// and matrices, with errors that name where (file and field) a value is.

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace ugv {

/// How deeply arrays and objects may nest in a JSON file read by ParseJson (the
/// project's files nest 6 levels); deeper input is refused while it is parsed,
/// before a tree is built, so no reader recurses or allocates without bound.
inline constexpr int kMaxJsonDepth = 100;

/// Parses `text`; throws InputError naming `where` (the file) for invalid JSON, a
/// number out of double's range ("a number is not a finite number") and nesting
/// deeper than kMaxJsonDepth. Tokens the message quotes are cut to a few dozen characters.
nlohmann::json ParseJson(std::string_view text, const std::string& where);

/// j[key]; throws InputError naming `where` when `j` is not an object holding it.
const nlohmann::json& JsonField(const nlohmann::json& j, const std::string& key,
                                const std::string& where);
/// j[key] as a number; throws InputError naming `where` otherwise.
double JsonNumber(const nlohmann::json& j, const std::string& key, const std::string& where);
/// An array of numbers (of `expected_size` unless negative).
Eigen::VectorXd JsonVector(const nlohmann::json& j, const std::string& where,
                           Eigen::Index expected_size = -1);
/// A non-empty array of rows of equal length.
Eigen::MatrixXd JsonMatrix(const nlohmann::json& j, const std::string& where);
nlohmann::json ToJson(const Eigen::VectorXd& v);
nlohmann::json ToJson(const Eigen::MatrixXd& m);

}  // namespace ugv
