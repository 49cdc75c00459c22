#pragma once
// Why a skill failed, as a type: what the robot's planner decides on, beside the reason text a
// person (or a language model's prompt) reads. No decision depends on the wording of a reason.
// The wire form is mnemo::msg::FailureCause (idl/mnemo/msg/planning.idl), in the same order.
#include <cstdint>

namespace mnemo {

enum class FailureCause : uint8_t {
  kNone = 0,
  kBadCall,         ///< wrong arguments, no skill calls, a malformed action
  kUnknownName,     ///< no entity, room or receptacle of that name
  kNoPath,          ///< no reachable floor next to the target
  kNotFound,        ///< pick: nothing of the commanded category where it was expected
  kNotInView,       ///< pick: the object is not in view from where the robot stands
  kHandFull,        ///< pick: the hand already holds something
  kHandEmpty,       ///< place: the hand holds nothing
  kNotHeld,         ///< place: the hand holds something else
  kInsideClosed,    ///< pick: the object is inside a closed container
  kClosed,          ///< place: the receptacle is closed
  kOutOfReach,
  kNotOpenable,
  kAlreadyOpen,
  kAlreadyClosed,
  kWrongRelation,   ///< place: on where it must be within, or the other way round
  kDoesNotFit,
  kEpisodeDone,
};

/// "not_found", "hand_empty": for logs and stored records.
const char* FailureCauseName(FailureCause c);

}  // namespace mnemo
