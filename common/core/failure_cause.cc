#include "core/failure_cause.h"

namespace mnemo {

const char* FailureCauseName(FailureCause c) {
  switch (c) {
    case FailureCause::kNone: return "none";
    case FailureCause::kBadCall: return "bad_call";
    case FailureCause::kUnknownName: return "unknown_name";
    case FailureCause::kNoPath: return "no_path";
    case FailureCause::kNotFound: return "not_found";
    case FailureCause::kNotInView: return "not_in_view";
    case FailureCause::kHandFull: return "hand_full";
    case FailureCause::kHandEmpty: return "hand_empty";
    case FailureCause::kNotHeld: return "not_held";
    case FailureCause::kInsideClosed: return "inside_closed";
    case FailureCause::kClosed: return "closed";
    case FailureCause::kOutOfReach: return "out_of_reach";
    case FailureCause::kNotOpenable: return "not_openable";
    case FailureCause::kAlreadyOpen: return "already_open";
    case FailureCause::kAlreadyClosed: return "already_closed";
    case FailureCause::kWrongRelation: return "wrong_relation";
    case FailureCause::kDoesNotFit: return "does_not_fit";
    case FailureCause::kEpisodeDone: return "episode_done";
  }
  return "none";
}

}  // namespace mnemo
