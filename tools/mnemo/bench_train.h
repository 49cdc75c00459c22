#pragma once
#include <CLI/CLI.hpp>

namespace mnemo::tools {
/// `mnemo bench train`: rounds of rollouts through the real five services, DDAFT versus uniform
/// episode sampling at the same budget, each round's learned likelihoods evaluated on held-out
/// homes beside uniform and privileged-count likelihoods.
void AddTrainBench(CLI::App& bench, int* exit_code);
}  // namespace mnemo::tools
