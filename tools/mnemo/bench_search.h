#pragma once
#include <CLI/CLI.hpp>

namespace mnemo::tools {
/// `mnemo bench search`: object search on generated homes with likelihoods learned from separate
/// training homes: mean cost in metres for myopic-optimistic, myopic-learned, lsp and oracle, the
/// reductions, and planning time per decision; the LLM-LSP paper's figures beside ours.
void AddSearchBench(CLI::App& bench, int* exit_code);
}  // namespace mnemo::tools
