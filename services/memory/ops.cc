#include "ops.h"

#include <cctype>
#include <charconv>
#include <set>

namespace mnemo::memory {
namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

bool ParseUint(std::string_view s, uint64_t max, uint64_t* out) {
  if (s.empty() || s.size() > 10) return false;
  for (char c : s) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  }
  uint64_t v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || v > max) return false;
  *out = v;
  return true;
}

bool ConsumePrefix(std::string_view* s, std::string_view prefix) {
  if (s->substr(0, prefix.size()) != prefix) return false;
  s->remove_prefix(prefix.size());
  return true;
}

// "(u,v):description" -> fields.
bool ParseCoordsAndDescription(std::string_view s, Op* op, std::string* why) {
  s = Trim(s);
  if (!ConsumePrefix(&s, "(")) {
    *why = "expected '(' before the pixel coordinates";
    return false;
  }
  const auto close = s.find(')');
  if (close == std::string_view::npos) {
    *why = "missing ')'";
    return false;
  }
  const std::string_view coords = s.substr(0, close);
  const auto comma = coords.find(',');
  uint64_t u, v;
  if (comma == std::string_view::npos || !ParseUint(Trim(coords.substr(0, comma)), 65535, &u) ||
      !ParseUint(Trim(coords.substr(comma + 1)), 65535, &v)) {
    *why = "pixel coordinates must be (u,v) with non-negative integers";
    return false;
  }
  s.remove_prefix(close + 1);
  s = Trim(s);
  if (!ConsumePrefix(&s, ":")) {
    *why = "expected ':' after the pixel coordinates";
    return false;
  }
  Description d;
  if (!ParseDescription(s, &d, why)) return false;
  op->u = static_cast<int>(u);
  op->v = static_cast<int>(v);
  op->description = std::string(Trim(s));
  return true;
}

bool ValidName(std::string_view s, bool allow_space) {
  if (s.empty() || s.size() > 64) return false;
  for (char c : s) {
    const auto uc = static_cast<unsigned char>(c);
    if (!(std::isalnum(uc) || c == '_' || c == '-' || (allow_space && c == ' '))) return false;
  }
  return true;
}

}  // namespace

std::string FormatDescription(const Description& d) {
  std::string out = d.category;
  if (d.state != EntityState::kNone) out += ", " + std::string(EntityStateName(d.state));
  if (!d.relation.empty()) out += ", " + d.relation + " " + d.target;
  return out;
}

bool ParseDescription(std::string_view text, Description* out, std::string* error) {
  Description d;
  size_t start = 0;
  int part = 0;
  text = Trim(text);
  if (text.empty()) {
    *error = "empty description";
    return false;
  }
  while (start <= text.size()) {
    const auto comma = text.find(',', start);
    const std::string_view tok = Trim(text.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (part == 0) {
      if (!ValidName(tok, true)) {
        *error = "bad category '" + std::string(tok) + "'";
        return false;
      }
      d.category = std::string(tok);
    } else if (const auto state = ParseEntityState(tok); state && *state != EntityState::kNone) {
      if (d.state != EntityState::kNone) {
        *error = "two states in one description";
        return false;
      }
      d.state = *state;
    } else if (tok.substr(0, 3) == "on " || tok.substr(0, 3) == "in ") {
      const std::string_view target = Trim(tok.substr(3));
      if (!d.relation.empty() || !ValidName(target, false)) {
        *error = "bad relation '" + std::string(tok) + "'";
        return false;
      }
      d.relation = std::string(tok.substr(0, 2));
      d.target = std::string(target);
    } else {
      *error = "unknown description part '" + std::string(tok) + "' (expected open|closed|held, on X, in X)";
      return false;
    }
    ++part;
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  if (d.state == EntityState::kHeld && !d.relation.empty()) {
    *error = "a held entity rests on nothing";
    return false;
  }
  *out = d;
  return true;
}

std::string FormatOp(const Op& op) {
  switch (op.kind) {
    case OpKind::kAdd:
      return "Add (" + std::to_string(op.u) + "," + std::to_string(op.v) + "):" + op.description;
    case OpKind::kUpdate:
      return "Update " + std::to_string(op.id) + " (" + std::to_string(op.u) + "," + std::to_string(op.v) + "):" + op.description;
    case OpKind::kRemove:
      return "Remove " + std::to_string(op.id);
    case OpKind::kNoUpdates:
      return "No updates";
  }
  return "";
}

std::string FormatOps(const std::vector<Op>& ops) {
  if (ops.empty()) return "No updates";
  std::string out;
  for (size_t i = 0; i < ops.size(); ++i) {
    if (i) out += '\n';
    out += FormatOp(ops[i]);
  }
  return out;
}

bool ParseOps(std::string_view text, std::vector<Op>* ops, std::string* error) {
  std::vector<Op> out;
  std::set<uint32_t> touched;
  bool no_updates = false;
  size_t start = 0;
  int line_no = 0;
  if (text.size() > 1 << 20) {
    *error = "ops text larger than 1 MiB";
    return false;
  }
  while (start < text.size()) {
    const auto nl = text.find('\n', start);
    std::string_view line = text.substr(start, nl == std::string_view::npos ? std::string_view::npos : nl - start);
    start = nl == std::string_view::npos ? text.size() : nl + 1;
    ++line_no;
    line = Trim(line);
    if (line.empty()) continue;
    for (char c : line) {
      if (static_cast<unsigned char>(c) < 0x20 && c != '\t') {
        *error = "line " + std::to_string(line_no) + ": control character";
        return false;
      }
    }
    auto fail = [&](const std::string& why) {
      *error = "line " + std::to_string(line_no) + ": " + why + " in '" + std::string(line.substr(0, 80)) + "'";
      return false;
    };
    Op op;
    std::string why;
    std::string_view rest = line;
    if (line == "No updates") {
      no_updates = true;
      continue;
    } else if (ConsumePrefix(&rest, "Add ")) {
      op.kind = OpKind::kAdd;
      if (!ParseCoordsAndDescription(rest, &op, &why)) return fail(why);
    } else if (ConsumePrefix(&rest, "Update ")) {
      op.kind = OpKind::kUpdate;
      rest = Trim(rest);
      const auto sp = rest.find(' ');
      uint64_t id;
      if (sp == std::string_view::npos || !ParseUint(rest.substr(0, sp), 0xffffffffu, &id)) return fail("expected 'Update k (u,v):description'");
      op.id = static_cast<uint32_t>(id);
      if (!ParseCoordsAndDescription(rest.substr(sp + 1), &op, &why)) return fail(why);
    } else if (ConsumePrefix(&rest, "Remove ")) {
      op.kind = OpKind::kRemove;
      uint64_t id;
      if (!ParseUint(Trim(rest), 0xffffffffu, &id)) return fail("expected 'Remove k' with an entity id");
      op.id = static_cast<uint32_t>(id);
    } else {
      return fail("unknown operation (Add, Update, Remove, No updates)");
    }
    if (op.kind != OpKind::kAdd && !touched.insert(op.id).second) return fail("entity " + std::to_string(op.id) + " changed twice");
    out.push_back(std::move(op));
  }
  if (no_updates && !out.empty()) {
    *error = "'No updates' together with other operations";
    return false;
  }
  if (!no_updates && out.empty()) {
    *error = "no operation (an empty batch is written 'No updates')";
    return false;
  }
  *ops = std::move(out);
  return true;
}

}  // namespace mnemo::memory
