#pragma once
// EPM update examples for fine-tuning the vlm proposer's model (EPM paper §3-4): one row per
// frame the memory turned into ops, with the request the vlm proposer sends for that frame (its
// image, the camera pose, the detector's boxes, the memory before it as text) and the ops as the
// answer. The ops are the memory's own, with what the robot later learned about its entities put
// right (`mnemo export --recording`, docs/services/memory.md "EPM datasets").
//
// The corrections come from the robot's own experience, as a real robot would have it, never
// from the simulator's truth: a pick of an entity that failed because nothing of its kind was
// where the memory said, and the close look at the spot then saw
//   - another category: the entity was that category all along (its Adds and Updates relabelled);
//   - nothing: the entity was a phantom (its Adds and Updates dropped from the answer).
// A pick of an entity that succeeded confirms its label.
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/ids.h"
#include "memory.h"
#include "mnemo/records/episode.pb.h"
#include "ops.h"

namespace mnemo::memory {

/// What an episode's picks said about the memory's entities, by entity id (the number a name ends
/// in: "mug_12" -> 12; a relabel keeps it).
struct LabelFeedback {
  std::map<uint32_t, std::string> relabel;  ///< id -> the category the close look saw
  std::set<uint32_t> phantom;               ///< the close look saw nothing there
  std::set<uint32_t> confirmed;             ///< picked: the label was right
  bool empty() const { return relabel.empty() && phantom.empty() && confirmed.empty(); }
};

/// Reads every pick of `r`: the failed call of a step that failed as not found (its typed cause,
/// StepRecord.failure_cause), with its close look's report (StepRecord.seen_instead: a category,
/// "" nothing), and the picks that ran. The newest report about an entity wins; a later
/// successful pick of it clears a phantom.
LabelFeedback LabelFeedbackOf(const records::EpisodeRecord& r);

using mnemo::EntityIdOfName;  // core/ids.h: only picks are read, and only objects are picked

struct CorrectedOps {
  std::vector<Op> ops;  ///< "No updates" is the empty batch (FormatOps)
  int relabelled = 0, dropped = 0;
};

/// `ops` (as the memory applied them: an Add carries the id it was given) with `feedback` put
/// right. A description that does not parse is left as it was.
CorrectedOps CorrectOps(const std::vector<Op>& ops, const LabelFeedback& feedback);

/// `ops` in the form a VLM can write for this frame. The geometric proposer also changes an
/// entity's relation or state without a pixel (u = v = -1), and may change one entity twice in a
/// frame; the op language has a pixel for every Add and Update and one op per entity. So the ops
/// of one entity become one, at its first pixel, with its last description; an op with no pixel
/// gets the pixel its entity's centroid (`positions`, world, metres, one per op) projects to, and
/// is left out, counted in `inexpressible`, where that falls off the image or behind the camera.
std::vector<Op> ExpressibleOps(const std::vector<Op>& ops, const std::vector<Eigen::Vector3d>& positions, const FrameView& frame,
                               int* inexpressible);

}  // namespace mnemo::memory
