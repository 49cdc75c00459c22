#pragma once
// COCO's class names as the household types of mnemo's world (ProcTHOR's object types, the names
// the planner's likelihoods and its users' tasks use): couch is a Sofa, tv a Television. Classes
// that are no object of a home's memory (people and pets move by themselves; vehicles, animals and
// street furniture in a home are most likely confusions) map to nothing.
#include <optional>
#include <string>

namespace mnemo::detector {

/// The household type of COCO class `name` ("potted plant" -> "HousePlant"); nullopt for a class
/// that is no household object, or a name that is not COCO's.
std::optional<std::string> HouseholdType(const std::string& coco_name);

}  // namespace mnemo::detector
