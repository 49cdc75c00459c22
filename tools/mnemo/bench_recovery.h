#pragma once
#include <CLI/CLI.hpp>

namespace mnemo::tools {
/// `mnemo bench recovery`: how long the frame path stops when the memory is SIGKILLed mid-batch
/// with the default lease, against the same batch with no kill.
void AddRecoveryBench(CLI::App& bench, int* exit_code);
}  // namespace mnemo::tools
