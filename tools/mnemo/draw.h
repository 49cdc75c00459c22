#pragma once
#include <CLI/CLI.hpp>

namespace mnemo::tools {
/// `mnemo draw home` (top-down PNG of a generated home and a tour through it) and `mnemo draw
/// frame` (rendered RGB, depth and instance images), so a person can see the world.
void AddDrawCommands(CLI::App& app, int* exit_code);
}  // namespace mnemo::tools
