#pragma once
// Steps as programs (Octopus): a short sequence of skill calls and the target state it should
// reach, with a text form
//   navigate("counter_top_1"); pick("mug_7")        target: holding(mug_7)
// a formatter, and a parser that checks skills and arity, resolves near-miss entity names against
// what the memory knows ("Counter_Top 1" -> counter_top_1) and rejects the rest with a reason.
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace mnemo::planning {

struct Call {
  std::string name;               ///< skill ("navigate", ...) or predicate ("holding", ...), lower case
  std::vector<std::string> args;
  /// Where the first argument is believed to be (world, metres); not part of the text form.
  std::optional<Eigen::Vector3d> target_position;
};

/// Skills and their arity: navigate/explore/open/close/pick 1, place 3 (object, on|within,
/// receptacle), wait/done 0.
bool IsSkill(const std::string& name, int* arity = nullptr);
/// Target predicates: on/within 2, holding/found/at/open/closed 1.
bool IsPredicate(const std::string& name, int* arity = nullptr);

/// `navigate("a"); pick("b")`. Arguments are quoted, except the relation of place.
std::string FormatCalls(const std::vector<Call>& calls);
/// Target predicates: `holding(mug_7); on(mug_7, table_1)`.
std::string FormatTarget(const std::vector<Call>& predicates);

/// Parses a program (skills) or a target (predicates). Strict: unknown names, wrong arity,
/// unbalanced quotes or parentheses, empty programs are errors naming the call.
bool ParseProgram(const std::string& text, std::vector<Call>* calls, std::string* error);
bool ParseTarget(const std::string& text, std::vector<Call>* predicates, std::string* error);

/// Resolves entity arguments against `known` names (exact, then case/space/hyphen-insensitive,
/// then a unique best match within edit distance 2). Relations of place are not entities.
/// False with `error` naming the argument that matches nothing (or two things equally well).
bool ResolveNames(std::vector<Call>* calls, const std::vector<std::string>& known, std::string* error);

}  // namespace mnemo::planning
