#pragma once
#include <CLI/CLI.hpp>

namespace mnemo::tools {
/// `mnemo bench tasks`: rearrangement and multi-object episodes with perception in the loop
/// (simulated robot -> memory -> planner), ground-truth and faulty detector: PARTNR metrics.
void AddTasksBench(CLI::App& bench, int* exit_code);
}  // namespace mnemo::tools
