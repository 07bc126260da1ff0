#pragma once
// The grey-box structures by name (`ugv identify --model greybox --structure
// NAME`, the "greybox" field of a model file). Built-in: devastator-tracks
// (greybox_devastator.h), cascaded-tanks (greybox_cascaded_tanks.h). A new
// structure is one file plus one line in the registry's list
// (greybox_registry.cpp), or RegisterGreyboxStructure at start-up
// (docs/identification.md, "Adding a grey-box structure"). A name
// "BASE+residualH" is the hybrid of a registered BASE with a residual network
// of H hidden units (hybrid.h), made on demand.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "ugv/sysid/greybox/greybox.h"

namespace ugv {

/// Adds a structure; throws InputError for an empty name, one already
/// registered, or parameter names that are empty or repeated. Register at
/// start-up: the registry is not meant to change while other threads use it.
void RegisterGreyboxStructure(std::shared_ptr<const GreyboxStructure> structure);
/// The structure called `name` (a registered one, or the hybrid of one), or nullptr.
std::shared_ptr<const GreyboxStructure> FindGreyboxStructure(std::string_view name);
/// The structure called `name`; throws InputError naming `where` and the
/// registered names otherwise.
std::shared_ptr<const GreyboxStructure> GreyboxStructureNamed(std::string_view name,
                                                              const std::string& where);
/// Every registered structure, in registration order.
std::vector<std::shared_ptr<const GreyboxStructure>> GreyboxStructures();
/// "devastator-tracks, cascaded-tanks".
std::string GreyboxStructureList();

}  // namespace ugv
