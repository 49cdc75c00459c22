#include "prompts.h"

#include <map>
#include <set>
#include <utility>

namespace mnemo::planning {

std::string PlannerSystemPrompt() {
  return "You control a home robot. Answer with the next step as a program of skill calls: navigate(x), "
         "explore(room), open(x), close(x), pick(x), place(x, on|within, y), wait(), done().";
}

std::string PlannerMemoryText(const std::vector<PromptObject>& objects) {
  std::map<std::string, std::set<std::string>> on;  // furniture -> "Category name (relation)"
  std::set<std::string> held;
  for (const auto& x : objects) {
    const std::string what = x.category + (x.name.empty() ? "" : " " + x.name);
    if (x.state == EntityState::kHeld) held.insert(what);
    else if (!x.relation.empty()) on[x.target].insert(what + " (" + x.relation + ")");
  }
  if (on.empty() && held.empty()) return "Memory: nothing seen yet.";
  std::string out = "Memory:";
  for (const auto& [target, what] : on) {
    out += "\n- " + target + ":";
    for (const auto& w : what) out += " " + w + ";";
  }
  if (!held.empty()) {
    out += "\n- holding:";
    for (const auto& w : held) out += " " + w + ";";
  }
  return out;
}

std::string PlannerHouseText(const std::vector<PromptFurniture>& furniture) {
  if (furniture.empty()) return "";
  std::map<std::pair<std::string, std::string>, std::vector<std::string>> rooms;  // (id, type) -> furniture
  for (const auto& f : furniture) rooms[{f.room_id, f.room_type}].push_back(f.id);
  std::string out = "House:";
  for (const auto& [room, ids] : rooms) {
    out += "\n- " + room.first + (room.second.empty() ? "" : " (" + room.second + ")") + ":";
    for (size_t i = 0; i < ids.size(); ++i) out += (i ? ", " : " ") + ids[i];
  }
  return out;
}

std::string PlannerPrompt(const std::string& house_text, const std::string& memory_text, const std::string& instruction, const std::vector<PromptStep>& steps) {
  std::string out = (house_text.empty() ? "" : house_text + "\n") + memory_text + "\nTask: " + instruction + "\nPrevious steps:";
  if (steps.empty()) out += " none.";
  for (size_t j = 0; j < steps.size(); ++j) {
    out += "\n" + std::to_string(j) + ". " + steps[j].program + " -> ";
    out += steps[j].ok ? "ok" : "failed: " + steps[j].error;
  }
  return out + "\nNext step:";
}

}  // namespace mnemo::planning
