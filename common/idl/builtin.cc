#include "idl/builtin.h"

#include <map>
#include <set>
#include <sstream>

namespace mnemo::idl {
namespace {

const IdlFile* FileNamed(std::string_view name) {
  for (const auto& f : BuiltinFiles()) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

std::vector<std::string> IncludesOf(std::string_view text) {
  std::vector<std::string> out;
  std::istringstream in{std::string(text)};
  std::string line;
  while (std::getline(in, line)) {
    const auto p = line.find("#include \"");
    if (p != 0) continue;
    const auto end = line.find('"', 10);
    if (end != std::string::npos) out.push_back(line.substr(10, end - 10));
  }
  return out;
}

// Depth-first: every include before its includer, each file once.
void Closure(const IdlFile& f, std::set<std::string_view>* seen, std::vector<const IdlFile*>* order) {
  if (!seen->insert(f.name).second) return;
  for (const auto& inc : IncludesOf(f.text)) {
    if (const IdlFile* g = FileNamed(inc)) Closure(*g, seen, order);
  }
  order->push_back(&f);
}

std::string WithoutPreprocessor(std::string_view text) {
  std::string out;
  std::istringstream in{std::string(text)};
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '#') continue;
    out += line;
    out += '\n';
  }
  return out;
}

std::string ClosureText(const IdlFile& f) {
  std::set<std::string_view> seen;
  std::vector<const IdlFile*> order;
  Closure(f, &seen, &order);
  std::string text;
  for (const IdlFile* g : order) text += "// " + std::string(g->name) + "\n" + WithoutPreprocessor(g->text);
  return text;
}

}  // namespace

std::string BuiltinSchemaText(std::string_view type_name) {
  // The defining file is the first (in dependency order) whose closure knows the type.
  for (const auto& f : BuiltinFiles()) {
    std::string text = ClosureText(f);
    Schema s;
    std::string error;
    if (!Schema::Parse(text, &s, &error)) continue;
    if (s.FindStruct(type_name) != nullptr) return text;
  }
  return "";
}

const Schema& BuiltinSchema() {
  static const Schema schema = [] {
    std::string all;
    for (const auto& f : BuiltinFiles()) all += WithoutPreprocessor(f.text);
    Schema s;
    std::string error;
    Schema::Parse(all, &s, &error);  // a unit test asserts this succeeds
    return s;
  }();
  return schema;
}

}  // namespace mnemo::idl
