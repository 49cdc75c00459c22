#pragma once
// Top-down maps of a home that a person can read: rooms (coloured by type, labelled inside the
// room, clear of walls), walls, doors, furniture (containers outlined red), objects labelled,
// the robot's path, and what the memory believes against the truth, with a legend. `mnemo draw
// home` and the run report draw with it. Image frame: column right = world x (east), row down =
// world -y; metres to pixels by `px_per_m`.
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "world/home.h"

namespace mnemo::tools {

/// A labelled point in the world frame (metres).
struct MapPoint {
  Eigen::Vector2d xy;
  std::string label;
};

struct MapLayers {
  /// Objects where they really are (default: the home's initial placement).
  std::optional<std::vector<MapPoint>> truth_objects;
  /// What the memory holds (its non-static entities' centroids and names).
  std::vector<MapPoint> memory_entities;
  std::vector<Eigen::Vector2d> path;  ///< the robot's path
  std::string title;                  ///< drawn above the map
  int px_per_m = 60;
};

/// How the labels went on a map: every room, furniture and object label is drawn, at one of its
/// own spots, or farther off with a leader line, or (when the map has no free room) over others.
struct LabelCounts {
  int at_anchor = 0;
  int with_leader = 0;
  int overlapping = 0;
  int total() const { return at_anchor + with_leader + overlapping; }
};

cv::Mat DrawHomeMap(const world::Home& home, const MapLayers& layers, LabelCounts* labels = nullptr);

}  // namespace mnemo::tools
