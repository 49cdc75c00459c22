#pragma once
// Between the memory's DDS messages and its core: pure conversions (what the memory reads from
// the static map and the detector, what it publishes of itself), and the perception metrics of a
// published memory state against the simulator's ground truth (for `mnemo run` and system tests).
#include <string>
#include <vector>

#include "detections.h"
#include "memory.h"
#include "mnemo/msg/perception.h"
#include "mnemo/msg/memory.h"
#include "mnemo/msg/sensor.h"
#include "mnemo/msg/world.h"
#include "ops.h"
#include "perception_metrics.h"

namespace mnemo::memory {

/// M^t as published, scored against what the ground truth says was observable so far.
GraphScores ScoreMemoryState(const msg::MemoryState& state, const msg::GroundTruth& truth);

/// The static map's furniture as boxes (world, metres); false with `why` naming one whose box is
/// not finite or has a negative size.
bool FurnitureOf(const msg::StaticMap& m, std::vector<Furniture>* out, std::string* why);
/// A detector's boxes and run-length masks as the label image and views the proposer reads;
/// false with `why` when they are of an image of another size than the frame's, or do not decode.
bool LabelImageOf(const msg::Detections& d, const msg::CameraIntrinsics& k, std::vector<uint16_t>* mask,
                  std::vector<DetectionView>* views, std::string* why);
/// The ops a frame made, with each changed entity's centroid as the memory now has it.
msg::MemoryUpdate UpdateOf(const std::string& robot, const std::string& episode, uint64_t frame_seq, const Memory& memory,
                           const std::vector<Op>& ops, const std::string& text);
/// M^t: every entity, with its one relation, after frame `frame_seq` and action `last_action_id`.
msg::MemoryState StateOf(const std::string& robot, const std::string& episode, uint64_t frame_seq,
                         const std::string& last_action_id, const Memory& memory, const msg::Time& stamp);

}  // namespace mnemo::memory
