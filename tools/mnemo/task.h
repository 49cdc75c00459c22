#pragma once
#include <CLI/CLI.hpp>

namespace mnemo::tools {
/// `mnemo up` (the stack, kept running) and `mnemo task "instruction"` (a task for a running stack).
void AddTaskCommands(CLI::App& app, int* exit_code);
}  // namespace mnemo::tools
