#pragma once
#include <CLI/CLI.hpp>

namespace mnemo::tools {
/// `mnemo bench memory`: the EPM on exploration tours of whole homes with a person moving
/// objects: node/edge P/R/F1 with the ground-truth and the faulty detector, Ceres versus running
/// mean centroid error, update time per frame; the paper's table beside ours.
void AddMemoryBench(CLI::App& bench, int* exit_code);
}  // namespace mnemo::tools
