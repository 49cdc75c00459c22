#pragma once
#include <CLI/CLI.hpp>

namespace mnemo::tools {
/// `mnemo run`: the main job on the built-in simulator. Starts the services as separate
/// processes on one domain, runs episodes, prints a progress line per step and a JSON summary.
void AddRunCommand(CLI::App& app, int* exit_code);
}  // namespace mnemo::tools
