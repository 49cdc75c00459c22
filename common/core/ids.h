#pragma once
// Identifiers that cross a process boundary (robot, episode, task, action ids) become file
// names, log fields and map keys, so each is checked once at the boundary: 1 to kMaxIdLength
// characters from [A-Za-z0-9_.:/-], no "..", not starting with '/' or '.'. A robot id is
// stricter still (no '/' or ':'), since it names files.
#include <cstdint>
#include <string>

namespace mnemo {

constexpr size_t kMaxIdLength = 63;

/// An episode/task/action id; false with `why`.
bool ValidId(const std::string& id, std::string* why);
/// A robot id: also no '/', ':' or '.' (it is a file name stem and a DDS key).
bool ValidRobotId(const std::string& id, std::string* why);

/// The entity id a movable entity's memory name ends in ("teddy_bear_27" -> 27; the memory's
/// EntityName, which keeps the id through a relabel); false for a name that ends in no number.
bool EntityIdOfName(const std::string& name, uint32_t* id);

}  // namespace mnemo
