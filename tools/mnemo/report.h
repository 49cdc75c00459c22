#pragma once
// The report `mnemo run` ends with: one folder holding index.html (opens offline: no script or
// style from anywhere else), report.json (the same numbers as the run's JSON) and maps/*.png (a
// top-down map per episode: rooms, furniture, the robot's path, the memory's entities against
// the truth, a legend).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "mnemo/msg/memory.h"
#include "mnemo/msg/world.h"

namespace mnemo::tools {

struct ReportEpisode {
  nlohmann::json metrics;  ///< the episode's entry of the run JSON (instruction, success, ...)
  uint64_t home_seed = 0;
  std::vector<Eigen::Vector2d> path;         ///< the robot's true path, world frame, m
  std::optional<msg::MemoryState> memory;    ///< the memory at the end
  std::optional<msg::GroundTruth> truth;     ///< the judge's truth at the end
};

/// Writes `dir`/index.html, report.json and maps/. False and `error` (naming the file) when a
/// file cannot be written.
bool WriteReport(const std::string& dir, const nlohmann::json& run, const std::vector<ReportEpisode>& episodes,
                 std::string* error);

}  // namespace mnemo::tools
