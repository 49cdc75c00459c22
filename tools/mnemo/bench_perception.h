#pragma once
#include <CLI/CLI.hpp>

namespace mnemo::tools {
/// `mnemo bench perception`: the real detector and the memory on real RGB-D recordings
/// (tests/data/rgbd/), through the real processes: detector frames per second on one core,
/// entities per object the detector saw, the spread of an entity's centroid across its views,
/// memory update time (replay.h).
void AddPerceptionBench(CLI::App& bench, int* exit_code);
}  // namespace mnemo::tools
