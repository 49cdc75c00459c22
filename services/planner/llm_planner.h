#pragma once
// The llm program planner (Octopus / the EPM paper's planner): a language model writes each step
// as a program of skill calls, prompted with the house, the memory text, the task and the
// previous steps with their errors (planning/prompts.h: the same prompt the exported datasets
// carry). The reply is parsed and name-resolved by the program parser; a reply that does not
// parse is sent back once with the parse error, and a second bad reply fails the step with the
// reason (it enters the history, so the next prompt shows it). A reply may give the step's
// target state on a "Target:" line; otherwise it is derived from the calls (pick -> holding,
// place -> on/within, open/close, navigate -> at), so the judge and the feedback tree work as
// with the model-based planner. No DDS.
#include <memory>
#include <string>
#include <vector>

#include "llm/chat_client.h"
#include "planning/prompts.h"
#include "task_planner.h"

namespace mnemo::planner {

struct LlmPlannerOptions {
  int max_steps = 60;
  /// Failed or rejected steps in a row before the task is given up.
  int max_consecutive_failures = 6;
};

/// What a planner's model replies did, for health and benchmarks.
struct LlmPlannerCounts {
  int64_t steps = 0, reprompts = 0, rejected_steps = 0, endpoint_failures = 0;
};

class LlmPlanner : public StepPlanner {
 public:
  /// `map` is borrowed and must outlive the planner. `house`: the static map's furniture with
  /// its rooms (room ids are what explore() takes).
  LlmPlanner(const planning::ReceptacleMap& map, std::vector<planning::PromptFurniture> house,
             std::shared_ptr<llm::ChatClient> client, std::string instruction, const LlmPlannerOptions& options = {});

  void Reset(const std::vector<Goal>& goals) override;
  Step Next(const MemoryView& memory, const Eigen::Vector2d& robot_xy) override;
  void OnResult(const Step& step, bool success, FailureCause cause, const std::string& reason) override;
  const LlmPlannerCounts& counts() const { return counts_; }

  /// The program and optional target of a reply: "Program:"/"Target:" lines, or the first line
  /// that looks like calls; code fences and a leading "Next step:" or step number are dropped.
  static void SplitReply(const std::string& reply, std::string* program, std::string* target);

 private:
  /// One parse of `reply` into `step`; false with `error` (what the model is told).
  bool Interpret(const std::string& reply, const MemoryView& memory, Step* step, std::string* error) const;
  bool GoalsHold(const MemoryView& memory) const;

  const planning::ReceptacleMap& map_;
  std::vector<planning::PromptFurniture> house_;
  std::shared_ptr<llm::ChatClient> client_;
  std::string instruction_;
  LlmPlannerOptions options_;
  std::vector<Goal> goals_;
  std::vector<planning::PromptStep> history_;
  LlmPlannerCounts counts_;
};

}  // namespace mnemo::planner
