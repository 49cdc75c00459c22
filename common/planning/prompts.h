#pragma once
// The language-model planner's prompt, one text for two uses: the llm program planner sends it
// (services/planner/llm_planner.h) and the exported fine-tuning datasets are written with it
// (services/feedback/datasets.h), so a model fine-tuned on the datasets is served the prompt it
// was trained on. A step's prompt is what a planner knew before it: the house (rooms and their
// furniture, from the static map), the memory (objects on or in furniture, and what the robot
// holds), the task, and the previous steps with their errors.
#include <string>
#include <vector>

#include "core/entity_state.h"

namespace mnemo::planning {

struct PromptObject {
  std::string name;      ///< memory entity name, "mug_12"; may be empty in old records
  std::string category;  ///< "Mug"
  std::string relation;  ///< "on" | "in" | "" (held, or nowhere known)
  std::string target;    ///< furniture id when relation is set
  EntityState state = EntityState::kNone;  ///< kHeld when in the hand
};

/// A piece of the static map, for the house description.
struct PromptFurniture {
  std::string id;         ///< "counter_top_1"
  std::string room_id;    ///< "room_2"
  std::string room_type;  ///< "kitchen"
};

struct PromptStep {
  std::string program;
  bool ok = false;
  std::string error;  ///< why it failed
};

/// The system message: the role and the skill vocabulary.
std::string PlannerSystemPrompt();
/// "Memory:\n- counter_top_1: Mug mug_12 (on); ...", or "Memory: nothing seen yet." when empty.
std::string PlannerMemoryText(const std::vector<PromptObject>& objects);
/// "House:\n- room_2 (kitchen): counter_top_1, fridge_1" (rooms by id), "" when unknown.
std::string PlannerHouseText(const std::vector<PromptFurniture>& furniture);
/// House text (when known), memory text, task, previous steps, "Next step:".
std::string PlannerPrompt(const std::string& house_text, const std::string& memory_text, const std::string& instruction,
                          const std::vector<PromptStep>& steps);

}  // namespace mnemo::planning
