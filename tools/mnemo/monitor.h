#pragma once
#include <CLI/CLI.hpp>

namespace mnemo::tools {

/// `mnemo health` (service health as JSON lines).
void AddMonitorCommands(CLI::App& app, int* exit_code);

}  // namespace mnemo::tools
