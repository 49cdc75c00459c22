// The step program and target parsers (the planner's and, later, a language model's output):
// no input crashes them; a rejection says why; what they accept is made of known skills or
// predicates with the right arity, and its text form parses back to the same calls.
#include <string>
#include <vector>

#include "fuzz_entry.h"
#include "planning/program.h"

namespace {

bool SameCalls(const std::vector<mnemo::planning::Call>& a, const std::vector<mnemo::planning::Call>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i].name != b[i].name || a[i].args != b[i].args) return false;
  return true;
}

}  // namespace

MNEMO_FUZZ_TARGET(program) {
  using namespace mnemo::planning;
  if (size == 0) return 0;
  // First byte: which parser; the rest is the text.
  const char mode = static_cast<char>(data[0]) % 3;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  std::vector<Call> calls;
  std::string error;
  const bool is_target = mode == 1;
  const bool ok = is_target ? ParseTarget(text, &calls, &error) : ParseProgram(text, &calls, &error);
  if (!ok) {
    MNEMO_FUZZ_CHECK(!error.empty());
    return 0;
  }
  MNEMO_FUZZ_CHECK(!calls.empty() || is_target);
  for (const auto& c : calls) {
    int arity = -1;
    MNEMO_FUZZ_CHECK(is_target ? IsPredicate(c.name, &arity) : IsSkill(c.name, &arity));
    MNEMO_FUZZ_CHECK(static_cast<int>(c.args.size()) == arity);
  }
  const std::string formatted = is_target ? FormatTarget(calls) : FormatCalls(calls);
  std::vector<Call> again;
  std::string error2;
  MNEMO_FUZZ_CHECK(is_target ? ParseTarget(formatted, &again, &error2) : ParseProgram(formatted, &again, &error2));
  MNEMO_FUZZ_CHECK(SameCalls(calls, again));
  if (mode == 2) {
    // Name resolution against a small memory: either every entity argument resolves to a known
    // name, or it fails saying which one did not.
    const std::vector<std::string> known = {"counter_top_1", "mug_7", "fridge_1", "mug_17", "table_1"};
    if (ResolveNames(&calls, known, &error)) {
      for (const auto& c : calls)
        for (size_t i = 0; i < c.args.size(); ++i) {
          if (c.name == "place" && i == 1) continue;  // the relation, not an entity
          bool found = false;
          for (const auto& k : known) found = found || k == c.args[i];
          MNEMO_FUZZ_CHECK(found);
        }
    } else {
      MNEMO_FUZZ_CHECK(!error.empty());
    }
  }
  return 0;
}
