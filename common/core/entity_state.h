#pragma once
// An entity's state, one enum for the memory, the planner and the prompts. The names are the
// memory's text format (EPM: "Fridge, open", "Mug, held") and the wire's (Entity.state on
// mnemo/memory/state, Sighting.state in records); code compares the enum, never the words.
#include <cstdint>
#include <optional>
#include <string_view>

namespace mnemo {

enum class EntityState : uint8_t {
  kNone,    ///< ""
  kOpen,    ///< "open": furniture that opens, open
  kClosed,  ///< "closed"
  kHeld,    ///< "held": in the robot's hand
};

constexpr std::string_view EntityStateName(EntityState s) {
  switch (s) {
    case EntityState::kOpen: return "open";
    case EntityState::kClosed: return "closed";
    case EntityState::kHeld: return "held";
    case EntityState::kNone: break;
  }
  return "";
}

/// The state a name stands for ("" is kNone); nullopt for any other word.
constexpr std::optional<EntityState> ParseEntityState(std::string_view name) {
  for (EntityState s : {EntityState::kNone, EntityState::kOpen, EntityState::kClosed, EntityState::kHeld}) {
    if (EntityStateName(s) == name) return s;
  }
  return std::nullopt;
}

}  // namespace mnemo
