#pragma once
// The EPM's operations and their text form, exactly as in the paper:
//   Add (u,v):description
//   Update k (u,v):description
//   Remove k
//   No updates
// (u,v) are pixel coordinates in the current frame (column, row); k is an entity id. A batch is
// one op per line; "No updates" stands alone. The parser is strict: anything else is rejected
// with a reason naming the line, and a rejected batch is applied not at all.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/entity_state.h"

namespace mnemo::memory {

enum class OpKind { kAdd, kUpdate, kRemove, kNoUpdates };

struct Op {
  OpKind kind = OpKind::kNoUpdates;
  uint32_t id = 0;  ///< Update/Remove target; for Add, filled with the new id once applied
  int u = -1, v = -1;
  std::string description;  ///< Add/Update, see Description
};

std::string FormatOp(const Op& op);
/// One op per line, no trailing newline; an empty batch formats as "No updates".
std::string FormatOps(const std::vector<Op>& ops);
/// False with `error` ("line 2: ...") on anything malformed; `ops` is then unchanged.
bool ParseOps(std::string_view text, std::vector<Op>* ops, std::string* error);

/// A description: "<category>[, <state>][, on|in <target>]", e.g. "Mug, on counter_top_1",
/// "Fridge, open". The category is open vocabulary (letters, digits, spaces, '_' and '-').
struct Description {
  std::string category;
  EntityState state = EntityState::kNone;
  std::string relation;  ///< "", "on", "in"
  std::string target;    ///< entity name when relation is set
};
std::string FormatDescription(const Description& d);
bool ParseDescription(std::string_view text, Description* out, std::string* error);

}  // namespace mnemo::memory
