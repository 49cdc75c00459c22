#pragma once
#include <CLI/CLI.hpp>

namespace mnemo::tools {

/// `mnemo topics` (the topic contract as a table) and `mnemo health` (service health as JSON).
void AddMonitorCommands(CLI::App& app, int* exit_code);

}  // namespace mnemo::tools
