#include "llm_planner.h"

#include <algorithm>
#include <cctype>
#include <sstream>

#include "core/text.h"

namespace mnemo::planner {

using planning::Call;

namespace {

bool StartsWithNoCase(const std::string& s, const std::string& prefix) {
  if (s.size() < prefix.size()) return false;
  for (size_t i = 0; i < prefix.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(s[i])) != std::tolower(static_cast<unsigned char>(prefix[i]))) return false;
  }
  return true;
}

/// What a step should make true, from its calls: the state after the last of them.
std::vector<Call> DeriveTarget(const std::vector<Call>& calls) {
  std::vector<Call> t;
  for (const auto& c : calls) {
    if (c.name == "pick" && c.args.size() == 1) {
      t.push_back({"holding", {c.args[0]}});
    } else if (c.name == "place" && c.args.size() == 3) {
      t.erase(std::remove_if(t.begin(), t.end(), [&](const Call& p) { return p.name == "holding" && p.args[0] == c.args[0]; }), t.end());
      t.push_back({c.args[1] == "within" ? "within" : "on", {c.args[0], c.args[2]}});
    } else if ((c.name == "open" || c.name == "close") && c.args.size() == 1) {
      t.push_back({c.name == "open" ? "open" : "closed", {c.args[0]}});
    } else if (c.name == "navigate" && c.args.size() == 1) {
      t.erase(std::remove_if(t.begin(), t.end(), [](const Call& p) { return p.name == "at"; }), t.end());
      t.push_back({"at", {c.args[0]}});
    }
  }
  return t;
}

}  // namespace

LlmPlanner::LlmPlanner(const planning::ReceptacleMap& map, std::vector<planning::PromptFurniture> house,
                       std::shared_ptr<llm::ChatClient> client, std::string instruction, const LlmPlannerOptions& options)
    : map_(map), house_(std::move(house)), client_(std::move(client)), instruction_(std::move(instruction)), options_(options) {}

void LlmPlanner::Reset(const std::vector<Goal>& goals) {
  goals_ = goals;
  history_.clear();
  ResetRun();
}

void LlmPlanner::SplitReply(const std::string& reply, std::string* program, std::string* target) {
  program->clear();
  target->clear();
  std::istringstream in(reply);
  std::string first_calls;
  for (std::string line; std::getline(in, line);) {
    line = Trim(line);
    if (line.empty() || line.rfind("```", 0) == 0) continue;
    if (StartsWithNoCase(line, "target:")) {
      *target = Trim(line.substr(7));
      continue;
    }
    if (StartsWithNoCase(line, "program:")) {
      *program = Trim(line.substr(8));
      continue;
    }
    if (StartsWithNoCase(line, "next step:")) line = Trim(line.substr(10));
    // "3. navigate(...)": a step number copied from the prompt's history.
    size_t i = 0;
    while (i < line.size() && std::isdigit(static_cast<unsigned char>(line[i]))) ++i;
    if (i > 0 && i + 1 < line.size() && line[i] == '.') line = Trim(line.substr(i + 1));
    if (first_calls.empty() && line.find('(') != std::string::npos) first_calls = line;
  }
  if (program->empty()) *program = first_calls.empty() ? Trim(reply) : first_calls;
}

bool LlmPlanner::Interpret(const std::string& reply, const MemoryView& memory, Step* step, std::string* error) const {
  std::string program, target;
  SplitReply(reply, &program, &target);
  // A trailing " -> ok" copied from the history format is no part of a program.
  const size_t arrow = program.find(" -> ");
  if (arrow != std::string::npos) program = program.substr(0, arrow);
  std::vector<std::string> known;
  for (const auto& o : memory.objects) known.push_back(o.name);
  for (const auto& r : map_.receptacles()) known.push_back(r.id);
  for (const auto& f : house_) known.push_back(f.room_id);
  std::sort(known.begin(), known.end());
  known.erase(std::unique(known.begin(), known.end()), known.end());
  std::vector<Call> calls, predicates;
  if (!planning::ParseProgram(program, &calls, error) || !planning::ResolveNames(&calls, known, error)) return false;
  if (!target.empty() && (!planning::ParseTarget(target, &predicates, error) || !planning::ResolveNames(&predicates, known, error))) {
    *error = "target: " + *error;
    return false;
  }
  *step = {};
  step->kind = StepKind::kLlm;
  step->calls = calls;
  step->target = target.empty() ? DeriveTarget(calls) : predicates;
  for (auto& c : step->calls) {
    if (c.args.empty()) continue;
    const int r = map_.Find(c.args[0]);
    if (r >= 0) {
      c.target_position = map_.receptacles()[r].box.center();
      continue;
    }
    for (const auto& o : memory.objects) {
      if (o.name == c.args[0]) c.target_position = o.centroid;
    }
  }
  return true;
}

bool LlmPlanner::GoalsHold(const MemoryView& memory) const {
  for (const auto& g : goals_) {
    bool held = false;
    for (const auto& o : memory.objects) {
      if (o.category != g.subject || o.state == EntityState::kHeld) continue;
      if (g.predicate == "found") held = true;
      const int r = map_.Find(o.target);
      if (r < 0 || map_.receptacles()[r].type != g.target) continue;
      if ((g.predicate == "on" && o.relation == "on") || (g.predicate == "within" && o.relation == "in")) held = true;
    }
    if (!held) return false;
  }
  return !goals_.empty();
}

Step LlmPlanner::Next(const MemoryView& memory, const Eigen::Vector2d&) {
  if (done_) return Done(reason_);
  std::vector<planning::PromptObject> objects;
  for (const auto& o : memory.objects) objects.push_back({o.name, o.category, o.relation, o.target, o.state});
  const std::string house_text = planning::PlannerHouseText(house_), memory_text = planning::PlannerMemoryText(objects);
  while (true) {
    if (steps_ >= options_.max_steps) return Done("step budget of " + std::to_string(options_.max_steps) + " spent");
    if (failures_ >= options_.max_consecutive_failures) {
      return Done("gave up after " + std::to_string(failures_) + " failed steps: " + reason_);
    }
    ++steps_;
    llm::Request req;
    req.messages.push_back(llm::Message::Text("system", planning::PlannerSystemPrompt()));
    req.messages.push_back(llm::Message::Text("user", planning::PlannerPrompt(house_text, memory_text, instruction_, history_)));
    llm::Reply reply = client_->Complete(req);
    if (!reply.ok) {
      ++counts_.endpoint_failures;
      return Done("model endpoint failed: " + reply.error);
    }
    Step step;
    std::string error;
    bool ok = Interpret(reply.content, memory, &step, &error);
    if (!ok) {
      ++counts_.reprompts;
      req.messages.push_back(llm::Message::Text("assistant", reply.content));
      req.messages.push_back(llm::Message::Text(
          "user", "That answer cannot be executed: " + error + ". Answer with the next step as one program of skill calls only."));
      const std::string first_error = error;
      reply = client_->Complete(req);
      if (!reply.ok) {
        ++counts_.endpoint_failures;
        return Done("model endpoint failed: " + reply.error);
      }
      ok = Interpret(reply.content, memory, &step, &error);
    }
    if (!ok) {
      // The step fails without running: it is in the history (so the model sees why) and counts
      // towards giving up, like a step that failed on the robot.
      ++counts_.rejected_steps;
      std::string shown = reply.content.substr(0, 200);
      std::replace(shown.begin(), shown.end(), '\n', ' ');
      history_.push_back({shown, false, "not a valid program: " + error});
      ++failures_;
      reason_ = "the model's program was rejected: " + error;
      continue;
    }
    ++counts_.steps;
    if (std::any_of(step.calls.begin(), step.calls.end(), [](const Call& c) { return c.name == "done"; })) {
      const bool hold = GoalsHold(memory);
      return Done(hold ? "goals hold" : "the model declared the task done", hold);
    }
    return step;
  }
}

void LlmPlanner::OnResult(const Step& step, bool success, FailureCause cause, const std::string& reason) {
  if (step.kind == StepKind::kDone) return;
  history_.push_back({planning::FormatCalls(step.calls), success, reason});
  CountOutcome(success, reason);
}

}  // namespace mnemo::planner
