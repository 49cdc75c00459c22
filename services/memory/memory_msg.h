#pragma once
// Between the memory's DDS messages and its core: the perception metrics of a published memory
// state against the simulator's ground truth (for `mnemo run` and system tests).
#include "mnemo/msg/memory.h"
#include "mnemo/msg/world.h"
#include "perception_metrics.h"

namespace mnemo::memory {

/// M^t as published, scored against what the ground truth says was observable so far.
GraphScores ScoreMemoryState(const msg::MemoryState& state, const msg::GroundTruth& truth);

}  // namespace mnemo::memory
