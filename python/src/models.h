#pragma once
// An identified model as Python holds it: the library's model and the
// provenance its file carries, so that load -> save keeps the file as it was.

#include <memory>
#include <nlohmann/json.hpp>

#include "ugv/sysid/identified_model.h"

namespace ugv::python {

struct PyModel {
  std::shared_ptr<const IdentifiedModel> model;
  nlohmann::json provenance = nlohmann::json::object();
};

}  // namespace ugv::python
