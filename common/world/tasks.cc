#include "world/tasks.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <map>
#include <set>

#include "world/home.h"
#include "world/household_stats.h"

namespace mnemo::world {
namespace {

// A name is an entity id when it is snake_case with a trailing number ("mug_3"), else a type.
bool IsEntityId(const std::string& name) {
  return !name.empty() && std::islower(static_cast<unsigned char>(name[0])) && name.find('_') != std::string::npos;
}

bool MatchesFurniture(const Home& home, int f, const std::string& name) {
  return f >= 0 && (IsEntityId(name) ? home.furniture[f].id == name : home.furniture[f].type == name);
}

// The objects a predicate's subject names: by id or by type. A name the world does not know
// ("mug_12", the memory's) names every object of its category, as a person watching would judge
// ("is it holding a mug?").
std::vector<int> SubjectsOf(const Home& home, const std::string& subject) {
  std::vector<int> out;
  for (size_t o = 0; o < home.objects.size(); ++o) {
    if (IsEntityId(subject) ? home.objects[o].id == subject : home.objects[o].type == subject) out.push_back(static_cast<int>(o));
  }
  if (out.empty() && IsEntityId(subject)) {
    const std::string category = subject.substr(0, subject.find_last_of('_'));
    for (size_t o = 0; o < home.objects.size(); ++o) {
      if (SnakeCase(home.objects[o].type) == category) out.push_back(static_cast<int>(o));
    }
  }
  return out;
}

}  // namespace

std::string TypeWords(const std::string& type) {
  // An acronym stays one ("CD", not "c d" or "cd").
  if (type.size() > 1 && std::all_of(type.begin(), type.end(), [](unsigned char c) { return std::isupper(c); })) return type;
  std::string s = SnakeCase(type);
  std::replace(s.begin(), s.end(), '_', ' ');
  return s;
}

std::string PluralWords(const std::string& type) {
  const std::string words = TypeWords(type);
  // Whole phrases first: mass nouns are counted in their units.
  static const std::map<std::string, std::string> kPhrases = {
      {"bread", "loaves of bread"}, {"toilet paper", "toilet paper rolls"}, {"lettuce", "heads of lettuce"}};
  if (auto it = kPhrases.find(words); it != kPhrases.end()) return it->second;
  const auto space = words.find_last_of(' ');
  const std::string head = space == std::string::npos ? "" : words.substr(0, space + 1);
  const std::string last = space == std::string::npos ? words : words.substr(space + 1);
  static const std::map<std::string, std::string> kIrregular = {
      {"knife", "knives"}, {"shelf", "shelves"}, {"leaf", "leaves"}, {"potato", "potatoes"}, {"tomato", "tomatoes"},
      {"mouse", "mice"},   {"person", "people"}, {"child", "children"}, {"foot", "feet"}, {"CD", "CDs"}};
  if (auto it = kIrregular.find(last); it != kIrregular.end()) return head + it->second;
  auto ends = [&](const std::string& suffix) {
    return last.size() >= suffix.size() && last.compare(last.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  if (ends("s") || ends("x") || ends("z") || ends("ch") || ends("sh")) return head + last + "es";
  if (last.size() > 1 && ends("y") && std::string("aeiou").find(last[last.size() - 2]) == std::string::npos) {
    return head + last.substr(0, last.size() - 1) + "ies";
  }
  return head + last + "s";
}

bool PlausibleTarget(const std::string& object_type, const std::string& receptacle_type) {
  // Throwing things away is not tidying, whatever the statistics say.
  if (receptacle_type == "GarbageCan") return false;
  const auto& contents = HouseholdStats::Default().receptacle_contents();
  const auto r = contents.find(receptacle_type);
  if (r == contents.end()) return false;
  const auto o = r->second.find(object_type);
  return o != r->second.end() && o->second >= kMinPlausibleP;
}

std::string FormatPredicate(const Predicate& p) {
  std::string out = p.predicate + "(" + p.subject + (p.all ? "*" : "");
  if (!p.target.empty()) out += ", " + p.target;
  return out + ")";
}

const char* FailureCauseName(FailureCause c) {
  switch (c) {
    case FailureCause::kBudget: return "budget";
    case FailureCause::kNotSearched: return "not_searched";
    case FailureCause::kMissedWhereSearched: return "missed_where_searched";
  }
  return "?";
}

FailureCause DiagnoseFailure(const Home& home, const Task& task, const std::vector<std::string>& visited,
                             double percent_complete, bool planner_gave_up_on_budget) {
  if (planner_gave_up_on_budget) return FailureCause::kBudget;
  const std::set<std::string> stood(visited.begin(), visited.end());
  // Goal objects the task needs (every instance for `all`, one otherwise) and how many of them
  // could be left undone without the robot ever standing where they were.
  int needed = 0, unvisited = 0;
  for (const auto& p : task.goals) {
    const std::vector<int> subjects = SubjectsOf(home, p.subject);
    const int instances = static_cast<int>(subjects.size());
    int away = 0;
    for (int o : subjects) {
      const int f = home.initial[o].furniture;
      if (f < 0 || !stood.count(home.furniture[f].id)) ++away;
    }
    if (instances == 0) continue;
    needed += p.all ? instances : 1;
    unvisited += p.all ? away : (away == instances ? 1 : 0);
  }
  const int undone = static_cast<int>(std::lround((1.0 - std::clamp(percent_complete, 0.0, 1.0)) * needed));
  return unvisited >= std::max(undone, 1) ? FailureCause::kNotSearched : FailureCause::kMissedWhereSearched;
}

Evaluation Evaluate(const World& world, const std::vector<Predicate>& predicates) {
  const Home& home = world.home();
  const WorldState& s = world.state();
  Evaluation ev;
  for (const auto& p : predicates) {
    const std::vector<int> subjects = SubjectsOf(home, p.subject);
    auto satisfied_by = [&](int o) {
      const auto& pl = s.placements[o];
      if (p.predicate == "on") return pl.relation == Relation::kOn && MatchesFurniture(home, pl.furniture, p.target);
      if (p.predicate == "within" || p.predicate == "in") {
        return pl.relation == Relation::kIn && MatchesFurniture(home, pl.furniture, p.target);
      }
      if (p.predicate == "holding") return s.held == o;
      if (p.predicate == "found") {
        // Found: the robot holds it, or stands within reach of it while it is exposed.
        return s.held == o || (world.ObjectExposed(o) && world.CanReach(o));
      }
      return false;
    };
    if (p.predicate == "open" || p.predicate == "closed" || p.predicate == "at") {
      bool any = false, ok = false;
      for (size_t f = 0; f < home.furniture.size(); ++f) {
        if (!MatchesFurniture(home, static_cast<int>(f), p.target.empty() ? p.subject : p.target)) continue;
        any = true;
        if (p.predicate == "open") ok = ok || s.open[f];
        if (p.predicate == "closed") ok = ok || !s.open[f];
        if (p.predicate == "at") ok = ok || world.DistanceToFurniture(static_cast<int>(f)) <= world.options().reach_m;
      }
      if (!any) ev.unknown = p.target.empty() ? p.subject : p.target;
      ev.total += 1;
      ev.satisfied += ok ? 1 : 0;
      continue;
    }
    if (subjects.empty()) {
      ev.unknown = p.subject;
      ev.total += 1;
      continue;
    }
    if (p.all) {
      for (int o : subjects) {
        ev.total += 1;
        ev.satisfied += satisfied_by(o) ? 1 : 0;
      }
    } else {
      ev.total += 1;
      ev.satisfied += std::any_of(subjects.begin(), subjects.end(), satisfied_by) ? 1 : 0;
    }
  }
  ev.percent_complete = ev.total > 0 ? static_cast<double>(ev.satisfied) / ev.total : 0.0;
  ev.success = ev.total > 0 && ev.satisfied == ev.total;
  return ev;
}

bool GenerateTask(const Home& home, TaskKind kind, Rng& rng, Task* task) {
  if (home.objects.empty()) return false;
  std::map<std::string, std::vector<int>> by_type;
  for (size_t o = 0; o < home.objects.size(); ++o) by_type[home.objects[o].type].push_back(static_cast<int>(o));
  std::set<std::string> surface_types, container_types;
  for (const auto& f : home.furniture) {
    (f.kind == ReceptacleKind::kContainer ? container_types : surface_types).insert(f.type);
  }
  task->kind = kind;
  task->goals.clear();
  if (kind == TaskKind::kSearch) {
    auto it = by_type.begin();
    std::advance(it, static_cast<long>(rng.Index(by_type.size())));
    task->instruction = "Find a " + TypeWords(it->first) + ".";
    task->goals.push_back({"found", it->first, "", false});
    return true;
  }
  std::vector<std::string> candidates;
  for (const auto& [type, list] : by_type) {
    if (kind == TaskKind::kRearrange || list.size() >= 2) candidates.push_back(type);
  }
  // Subjects in a random order; the first with a plausible target type where no instance of it
  // is now (so the task starts unsolved) makes the task.
  for (size_t k = candidates.size(); k > 1; --k) std::swap(candidates[k - 1], candidates[rng.Index(k)]);
  std::string subject, target;
  for (const auto& cand : candidates) {
    std::set<std::string> current;
    for (int o : by_type[cand]) current.insert(home.furniture[home.initial[o].furniture].type);
    std::vector<std::string> targets;
    for (const auto* types : {&surface_types, &container_types}) {
      for (const auto& t : *types) {
        if (!current.count(t) && PlausibleTarget(cand, t)) targets.push_back(t);
      }
    }
    if (targets.empty()) continue;
    subject = cand;
    target = targets[rng.Index(targets.size())];
    break;
  }
  if (subject.empty()) return false;
  const bool within = container_types.count(target) > 0;
  const std::string prep = within ? " in the " : " on the ";
  if (kind == TaskKind::kRearrange) {
    task->instruction = "Move the " + TypeWords(subject) + " to the " + TypeWords(target) + ".";
  } else {
    task->instruction = "Put all the " + PluralWords(subject) + prep + TypeWords(target) + ".";
  }
  task->goals.push_back({within ? "within" : "on", subject, target, kind == TaskKind::kMultiObject});
  return true;
}

namespace {

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool Strip(std::string* s, const std::string& prefix) {
  if (s->rfind(prefix, 0) != 0) return false;
  s->erase(0, prefix.size());
  return true;
}

// The type in `types` whose words (singular, or plural when `plural`) are `words`.
std::string MatchType(const std::set<std::string>& types, const std::string& words, bool plural) {
  for (const auto& t : types) {
    if (Lower(plural ? PluralWords(t) : TypeWords(t)) == words) return t;
  }
  return "";
}

std::string Known(const std::set<std::string>& types, bool plural) {
  std::string out;
  for (const auto& t : types) out += (out.empty() ? "" : ", ") + Lower(plural ? PluralWords(t) : TypeWords(t));
  return out;
}

}  // namespace

bool ParseInstruction(const Home& home, const std::string& instruction, Task* task, std::string* error) {
  std::set<std::string> objects, surfaces, containers;
  for (const auto& o : home.objects) objects.insert(o.type);
  for (const auto& f : home.furniture) (f.kind == ReceptacleKind::kContainer ? containers : surfaces).insert(f.type);
  std::set<std::string> receptacles = surfaces;
  receptacles.insert(containers.begin(), containers.end());
  std::string s = Lower(instruction);
  while (!s.empty() && (s.back() == '.' || std::isspace(static_cast<unsigned char>(s.back())))) s.pop_back();
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.erase(0, 1);
  auto object = [&](const std::string& words, bool plural, std::string* type) {
    *type = MatchType(objects, words, plural);
    if (type->empty()) *error = "no object \"" + words + "\" in " + home.id + " (it has: " + Known(objects, plural) + ")";
    return !type->empty();
  };
  auto receptacle = [&](const std::string& words, std::string* type) {
    *type = MatchType(receptacles, words, false);
    if (type->empty()) *error = "no receptacle \"" + words + "\" in " + home.id + " (it has: " + Known(receptacles, false) + ")";
    return !type->empty();
  };
  task->instruction = instruction;
  task->goals.clear();
  std::string subject, target;
  if (Strip(&s, "find a ") || Strip(&s, "find an ") || Strip(&s, "find the ")) {
    if (!object(s, false, &subject)) return false;
    task->kind = TaskKind::kSearch;
    task->goals.push_back({"found", subject, "", false});
    return true;
  }
  if (Strip(&s, "move the ")) {
    const size_t to = s.rfind(" to the ");
    if (to == std::string::npos) {
      *error = "\"Move the <object> to the <receptacle>\": no \" to the \" in \"" + instruction + "\"";
      return false;
    }
    if (!object(s.substr(0, to), false, &subject) || !receptacle(s.substr(to + 8), &target)) return false;
    task->kind = TaskKind::kRearrange;
    task->goals.push_back({containers.count(target) ? "within" : "on", subject, target, false});
    return true;
  }
  if (Strip(&s, "put all the ")) {
    size_t at = std::string::npos, len = 0;
    for (const char* prep : {" on the ", " in the "}) {
      const size_t k = s.rfind(prep);
      if (k != std::string::npos && (at == std::string::npos || k > at)) {
        at = k;
        len = std::strlen(prep);
      }
    }
    if (at == std::string::npos) {
      *error = "\"Put all the <objects> on|in the <receptacle>\": no \" on the \" or \" in the \" in \"" + instruction + "\"";
      return false;
    }
    if (!object(s.substr(0, at), true, &subject) || !receptacle(s.substr(at + len), &target)) return false;
    task->kind = TaskKind::kMultiObject;
    task->goals.push_back({containers.count(target) ? "within" : "on", subject, target, true});
    return true;
  }
  *error = "\"" + instruction + "\" is none of: \"Find a <object>.\", \"Move the <object> to the <receptacle>.\", "
           "\"Put all the <objects> on|in the <receptacle>.\"";
  return false;
}

bool TaskForHome(uint64_t seed, Task* task) {
  const Home home = GenerateHome(seed);
  Rng rng(seed * 31 + 7);
  const auto kind = (seed % 2 == 0) ? TaskKind::kRearrange : TaskKind::kMultiObject;
  return GenerateTask(home, kind, rng, task);
}

}  // namespace mnemo::world
