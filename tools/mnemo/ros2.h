#pragma once
// `mnemo ros2 ...`: mnemo_msgs for a ROS 2 workspace, type hashes, the ROS 2 topic map.
#include <CLI/CLI.hpp>

namespace mnemo::tools {

/// `mnemo ros2 msgs`, `mnemo ros2 hash`, `mnemo ros2 topics`.
void AddRos2Commands(CLI::App& app, int* exit_code);

}  // namespace mnemo::tools
