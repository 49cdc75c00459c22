#pragma once
#include <CLI/CLI.hpp>

namespace mnemo::tools {
/// `mnemo export --db F --out DIR`: the feedback database as JSONL datasets for LLM fine-tuning
/// (SFT, preference, stepwise, unpaired, RFT; services/feedback/datasets.h). Prints a JSON summary.
void AddExportCommand(CLI::App& app, int* exit_code);
}  // namespace mnemo::tools
