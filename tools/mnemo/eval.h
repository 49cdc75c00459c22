#pragma once
#include <CLI/CLI.hpp>

namespace mnemo::tools {
/// `mnemo eval --db FILE | --recording FILE.mcap`: PARTNR metrics of episodes already run.
void AddEvalCommand(CLI::App& app, int* exit_code);
}  // namespace mnemo::tools
