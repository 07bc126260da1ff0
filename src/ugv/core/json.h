#pragma once
// Reading and writing model files and reports: JSON fields and Eigen vectors
// and matrices, with errors that name where (file and field) a value is.

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>

namespace ugv {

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
