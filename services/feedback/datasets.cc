#include "datasets.h"

#include <fstream>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "planning/prompts.h"

namespace mnemo::feedback {
namespace {

using nlohmann::json;

std::vector<planning::PromptObject> MemoryBefore(const records::EpisodeRecord& r, int k) {
  // The memory a planner had before step k: the newest memory read of an earlier step.
  std::vector<planning::PromptObject> out;
  for (int j = k - 1; j >= 0; --j) {
    if (!r.steps(j).has_memory_after()) continue;
    for (const auto& x : r.steps(j).memory_after())
      out.push_back({x.name(), x.category(), x.relation(), x.target(), ParseEntityState(x.state()).value_or(EntityState::kNone)});
    break;
  }
  return out;
}

json User(const std::string& text) { return json::array({{{"role", "system"}, {"content", planning::PlannerSystemPrompt()}}, {{"role", "user"}, {"content", text}}}); }
json Assistant(const std::string& text) { return json::array({{{"role", "assistant"}, {"content", text}}}); }

}  // namespace

std::string StepPrompt(const records::EpisodeRecord& r, int k) {
  std::vector<planning::PromptStep> steps;
  for (int j = 0; j < k; ++j) {
    const auto& s = r.steps(j);
    steps.push_back({s.program(), s.step_value(), s.failure_reason().empty() ? s.step_reason() : s.failure_reason()});
  }
  std::vector<planning::PromptFurniture> house;
  for (const auto& f : r.furniture()) house.push_back({f.id(), f.room_id(), f.room_type()});
  return planning::PlannerPrompt(planning::PlannerHouseText(house), planning::PlannerMemoryText(MemoryBefore(r, k)), r.instruction(),
                                 steps);
}

bool ExportDatasets(store::EpisodeStore& store, const std::string& dir, ExportCounts* n, std::string* error) {
  *n = {};
  const char* names[] = {"sft", "preference", "stepwise", "unpaired", "rft"};
  std::map<std::string, std::ofstream> out;
  for (const char* name : names) {
    const std::string path = dir + "/" + name + ".jsonl";
    out[name].open(path, std::ios::trunc);
    if (!out[name]) {
      *error = path + ": cannot write";
      return false;
    }
  }
  auto line = [&](const char* file, const json& j) { out[file] << j.dump() << "\n"; };
  const bool ok = store.ForEachEpisode([&](const records::EpisodeRecord& r) {
    if (!r.complete() || r.steps_size() == 0) {
      ++n->skipped_incomplete;
      return true;
    }
    ++n->episodes;
    json completions = json::array(), labels = json::array();
    for (int k = 0; k < r.steps_size(); ++k) {
      const auto& s = r.steps(k);
      const json prompt = User(StepPrompt(r, k));
      if (s.step_value()) {
        line("sft", {{"prompt", prompt}, {"completion", Assistant(s.program())}});
        ++n->sft;
      }
      if (s.task_value()) {
        line("rft", {{"prompt", prompt}, {"completion", Assistant(s.program())}});
        ++n->rft;
      }
      line("unpaired", {{"prompt", prompt}, {"completion", Assistant(s.program())}, {"label", s.step_value()}});
      ++n->unpaired;
      completions.push_back(s.program());
      labels.push_back(s.step_value());
      // A failed step and the first later sibling (same parent) that reached its target.
      if (!s.step_value()) {
        for (int j = k + 1; j < r.steps_size(); ++j) {
          const auto& b = r.steps(j);
          if (b.parent_node_id() != s.parent_node_id()) break;
          if (!b.step_value()) continue;
          line("preference", {{"prompt", prompt}, {"chosen", Assistant(b.program())}, {"rejected", Assistant(s.program())}});
          ++n->preference;
          break;
        }
      }
    }
    line("stepwise", {{"prompt", planning::PlannerSystemPrompt() + "\n" + StepPrompt(r, 0)}, {"completions", completions}, {"labels", labels}});
    ++n->stepwise;
    return true;
  }, error);
  if (!ok) return false;
  for (auto& [name, f] : out) {
    f.flush();
    if (!f) {
      *error = dir + "/" + name + ".jsonl: write failed";
      return false;
    }
  }
  return true;
}

}  // namespace mnemo::feedback
