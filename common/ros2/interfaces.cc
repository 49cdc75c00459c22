#include "ros2/interfaces.h"

#include <openssl/evp.h>

#include <algorithm>
#include <functional>
#include <regex>
#include <set>

namespace mnemo::ros2 {
namespace {

// .msg primitive -> FieldType id, after rosidl_adapter's msg -> idl mapping.
int PrimitiveId(std::string_view t) {
  static const std::map<std::string, int, std::less<>> kIds = {
      {"int8", 2},     {"uint8", 3},    {"char", 3},  // a .msg char is an idl uint8
      {"int16", 4},    {"uint16", 5},   {"int32", 6},    {"uint32", 7}, {"int64", 8}, {"uint64", 9},
      {"float32", 10}, {"float64", 11}, {"bool", 15},
      {"byte", 16},  // byte -> octet -> FIELD_TYPE_BYTE
      {"string", 17},  {"wstring", 18},
  };
  auto it = kIds.find(t);
  return it == kIds.end() ? 0 : it->second;
}

// The primitives rosbag2's definition search skips (local_message_definition_source.cpp).
bool SchemaPrimitive(const std::string& t) {
  static const std::set<std::string> kPrimitives = {"bool",  "byte",   "char",  "float32", "float64",
                                                    "int8",  "uint8",  "int16", "uint16",  "int32",
                                                    "uint32", "int64", "uint64", "string"};
  return kPrimitives.count(t) > 0;
}

bool ParseCount(const std::string& s, uint64_t* out) {
  if (s.empty() || s.size() > 19 || !std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return false;
  }
  *out = std::stoull(s);
  return true;
}

// rosidl_adapter's Type + rosidl_generator_type_description's serialize_field_type.
bool ResolveType(const std::string& type, const std::string& package, MsgField* f, std::string* why) {
  std::string base = type;
  int offset = 0;
  f->capacity = 0;
  if (!type.empty() && type.back() == ']') {
    const size_t open = type.rfind('[');
    if (open == std::string::npos) {
      *why = "unmatched ']' in type '" + type + "'";
      return false;
    }
    base = type.substr(0, open);
    const std::string bound = type.substr(open + 1, type.size() - open - 2);
    if (bound.empty()) {
      offset = kFieldSequenceOffset;
    } else if (bound.rfind("<=", 0) == 0) {
      offset = kFieldBoundedSequenceOffset;
      if (!ParseCount(bound.substr(2), &f->capacity)) {
        *why = "bad sequence bound in '" + type + "'";
        return false;
      }
    } else {
      offset = kFieldArrayOffset;
      if (!ParseCount(bound, &f->capacity)) {
        *why = "bad array size in '" + type + "'";
        return false;
      }
    }
  }
  f->string_capacity = 0;
  f->nested_type.clear();
  for (const char* s : {"string<=", "wstring<="}) {
    const std::string prefix = s;
    if (base.rfind(prefix, 0) == 0) {
      if (!ParseCount(base.substr(prefix.size()), &f->string_capacity)) {
        *why = "bad string bound in '" + type + "'";
        return false;
      }
      f->type_id = (prefix[0] == 'w' ? 22 : kFieldBoundedString) + offset;
      return true;
    }
  }
  if (const int id = PrimitiveId(base)) {
    f->type_id = id + offset;
    return true;
  }
  // A message: "Name" (this package), "pkg/Name" or "pkg/msg/Name".
  std::vector<std::string> parts;
  size_t start = 0;
  while (true) {
    const size_t slash = base.find('/', start);
    parts.push_back(base.substr(start, slash == std::string::npos ? std::string::npos : slash - start));
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
  std::string pkg, name;
  if (parts.size() == 1) {
    pkg = package;
    name = parts[0];
  } else if (parts.size() == 2) {
    pkg = parts[0];
    name = parts[1];
  } else if (parts.size() == 3) {
    pkg = parts[0];
    name = parts[2];
  } else {
    *why = "bad type '" + type + "'";
    return false;
  }
  if (pkg.empty() || name.empty()) {
    *why = "bad type '" + type + "'";
    return false;
  }
  f->nested_type = pkg + "/msg/" + name;
  f->type_id = kFieldNested + offset;
  return true;
}

std::string Package(const std::string& type_name) { return type_name.substr(0, type_name.find('/')); }

// "pkg/Name" or "pkg/msg/Name" as rosbag2 names a dependency -> the store's "pkg/msg/Name".
std::string StoreName(const std::string& dep) {
  const size_t slash = dep.find('/');
  if (dep.find('/', slash + 1) != std::string::npos) return dep;
  return dep.substr(0, slash) + "/msg/" + dep.substr(slash + 1);
}

void AppendJsonString(std::string* out, const std::string& s) {
  static const char* kHex = "0123456789abcdef";
  out->push_back('"');
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out->push_back('\\');
      out->push_back(static_cast<char>(c));
    } else if (c < 0x20 || c >= 0x7f) {  // json.dumps(ensure_ascii=True); names are ASCII anyway
      *out += "\\u00";
      out->push_back(kHex[c >> 4]);
      out->push_back(kHex[c & 15]);
    } else {
      out->push_back(static_cast<char>(c));
    }
  }
  out->push_back('"');
}

void AppendIndividual(std::string* out, const MsgDefinition& d) {
  *out += "{\"type_name\": ";
  AppendJsonString(out, d.type_name);
  *out += ", \"fields\": [";
  for (size_t i = 0; i < d.fields.size(); ++i) {
    const auto& f = d.fields[i];
    if (i) *out += ", ";
    *out += "{\"name\": ";
    AppendJsonString(out, f.name);
    *out += ", \"type\": {\"type_id\": " + std::to_string(f.type_id) + ", \"capacity\": " + std::to_string(f.capacity) +
            ", \"string_capacity\": " + std::to_string(f.string_capacity) + ", \"nested_type_name\": ";
    AppendJsonString(out, f.nested_type);
    *out += "}}";
  }
  *out += "]}";
}

}  // namespace

bool ParseMsg(const std::string& type_name, const std::string& text, MsgDefinition* out, std::string* error) {
  const std::string package = Package(type_name);
  MsgDefinition d;
  d.type_name = type_name;
  d.text = text;
  size_t start = 0;
  int line_no = 0;
  while (start <= text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    start = end + 1;
    ++line_no;
    std::replace(line.begin(), line.end(), '\t', ' ');
    if (const size_t hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    const size_t first = line.find_first_not_of(' ');
    if (first == std::string::npos) continue;
    line = line.substr(first, line.find_last_not_of(' ') - first + 1);
    const size_t space = line.find(' ');
    const std::string type = line.substr(0, space);
    std::string rest = space == std::string::npos ? "" : line.substr(line.find_first_not_of(' ', space));
    if (rest.empty()) {
      *error = type_name + " line " + std::to_string(line_no) + ": a type without a name: '" + line + "'";
      return false;
    }
    if (rest.find('=') != std::string::npos) continue;  // a constant: not part of the type
    MsgField f;
    f.name = rest.substr(0, rest.find(' '));
    f.type = type;
    std::string why;
    if (!ResolveType(type, package, &f, &why)) {
      *error = type_name + " line " + std::to_string(line_no) + ": " + why;
      return false;
    }
    d.fields.push_back(std::move(f));
  }
  if (d.fields.empty()) {
    // rosidl gives an empty message one member (an empty struct is not valid IDL).
    MsgField f;
    f.name = "structure_needs_at_least_one_member";
    f.type = "uint8";
    f.type_id = PrimitiveId("uint8");
    d.fields.push_back(f);
  }
  // rosbag2's MSG_FIELD_TYPE_REGEX over the whole text, comments included.
  static const std::regex kFieldType(R"((?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+)");
  std::set<std::string> deps;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), kFieldType); it != std::sregex_iterator(); ++it) {
    const std::string t = (*it)[1].str();
    if (SchemaPrimitive(t)) continue;
    deps.insert(t.find('/') != std::string::npos ? t : package + "/" + t);
  }
  d.schema_dependencies.assign(deps.begin(), deps.end());
  *out = std::move(d);
  return true;
}

bool MsgStore::Add(const std::string& type_name, const std::string& text, std::string* error) {
  MsgDefinition d;
  if (!ParseMsg(type_name, text, &d, error)) return false;
  types_[type_name] = std::move(d);
  return true;
}

const MsgDefinition* MsgStore::Find(std::string_view type_name) const {
  auto it = types_.find(type_name);
  return it == types_.end() ? nullptr : &it->second;
}

bool MsgStore::HashedJson(std::string_view type_name, std::string* json, std::string* error) const {
  const MsgDefinition* top = Find(type_name);
  if (!top) {
    *error = "no definition of " + std::string(type_name);
    return false;
  }
  // Every type referenced, transitively, once, sorted by name (extract_full_type_description).
  std::set<std::string> refs;
  std::vector<std::string> queue;
  for (const auto& f : top->fields) {
    if (!f.nested_type.empty()) queue.push_back(f.nested_type);
  }
  while (!queue.empty()) {
    const std::string t = queue.back();
    queue.pop_back();
    if (!refs.insert(t).second) continue;
    const MsgDefinition* d = Find(t);
    if (!d) {
      *error = std::string(type_name) + " references " + t + ", which has no definition";
      return false;
    }
    for (const auto& f : d->fields) {
      if (!f.nested_type.empty()) queue.push_back(f.nested_type);
    }
  }
  std::string out = "{\"type_description\": ";
  AppendIndividual(&out, *top);
  out += ", \"referenced_type_descriptions\": [";
  bool first = true;
  for (const auto& r : refs) {
    if (!first) out += ", ";
    first = false;
    AppendIndividual(&out, *Find(r));
  }
  out += "]}";
  *json = std::move(out);
  return true;
}

bool MsgStore::TypeHash(std::string_view type_name, std::string* hash, std::string* error) const {
  std::string json;
  if (!HashedJson(type_name, &json, error)) return false;
  *hash = "RIHS01_" + Sha256Hex(json);
  return true;
}

bool MsgStore::SchemaText(std::string_view type_name, std::string* text, std::string* error) const {
  std::set<std::string> seen;
  std::function<bool(const std::string&, int, std::string*)> append = [&](const std::string& name, int depth,
                                                                          std::string* out) {
    if (depth <= 0) {
      *error = "reached the maximum depth resolving the definition of " + std::string(type_name);
      return false;
    }
    const MsgDefinition* d = Find(StoreName(name));
    if (!d) {
      *error = std::string(type_name) + " needs " + name + ", which has no definition";
      return false;
    }
    *out += d->text;
    for (const auto& dep : d->schema_dependencies) {
      if (!seen.insert(dep).second) continue;
      *out += "\n" + std::string(80, '=') + "\nMSG: " + dep + "\n";
      if (!append(dep, depth - 1, out)) return false;
    }
    return true;
  };
  std::string out;
  if (!append(std::string(type_name), 50, &out)) return false;  // a bound on nesting, as rosbag2 has
  *text = std::move(out);
  return true;
}

std::string Sha256Hex(std::string_view data) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  EVP_Digest(data.data(), data.size(), md, &n, EVP_sha256(), nullptr);
  static const char* kHex = "0123456789abcdef";
  std::string s;
  for (unsigned int i = 0; i < n; ++i) {
    s.push_back(kHex[md[i] >> 4]);
    s.push_back(kHex[md[i] & 15]);
  }
  return s;
}

}  // namespace mnemo::ros2
