#pragma once
#include <CLI/CLI.hpp>

namespace mnemo::tools {
/// `mnemo bench scale`: episodes per minute, CPU and RSS per service for 1, 2 and 4 simulated
/// robots against one memory, planner, feedback collector and trainer.
void AddScaleBench(CLI::App& bench, int* exit_code);
}  // namespace mnemo::tools
