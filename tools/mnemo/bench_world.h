#pragma once
#include <CLI/CLI.hpp>

namespace mnemo::tools {
/// `mnemo bench world`: home generation time, render time per frame at 320x240 and 640x480
/// (against a brute-force ray-casting baseline in the same run), and the frame rate of the
/// camera_source core.
void AddWorldBench(CLI::App& bench, int* exit_code);
}  // namespace mnemo::tools
