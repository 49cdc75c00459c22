#pragma once
// Datasets for fine-tuning a language-model planner elsewhere, from the feedback database, in the
// conversational JSONL forms TRL and OpenRLHF read directly (schema: docs/services/feedback.md,
// "Datasets"):
//   sft.jsonl         prompt / completion       steps that reached their target state
//   preference.jsonl  prompt / chosen / rejected siblings: a failed step and the one that then
//                                               succeeded from the same state
//   stepwise.jsonl    prompt / completions / labels   whole episodes, a label per step value
//   unpaired.jsonl    prompt / completion / label     every step with its step value
//   rft.jsonl         prompt / completion       steps of successful episodes only (task value)
// A step's prompt is the llm program planner's (common/planning/prompts.h): the house, the memory
// after the previous step, the task, and the previous steps with their errors, so a model tuned
// on these files is served the prompt it learnt. Incomplete episodes are left out.
#include <string>

#include "store/episode_store.h"

namespace mnemo::feedback {

struct ExportCounts {
  int episodes = 0, skipped_incomplete = 0;
  int sft = 0, preference = 0, stepwise = 0, unpaired = 0, rft = 0;
};

/// Writes the five files into `out_dir` (which must exist). False with `error` naming the file.
bool ExportDatasets(store::EpisodeStore& store, const std::string& out_dir, ExportCounts* counts, std::string* error);

/// The prompt text of step `k` of `r` (shared by every file).
std::string StepPrompt(const records::EpisodeRecord& r, int k);

}  // namespace mnemo::feedback
