#include "idl/schema.h"

#include <cctype>

namespace mnemo::idl {

size_t PrimitiveSize(Kind kind) {
  switch (kind) {
    case Kind::kBool: case Kind::kOctet: case Kind::kChar: case Kind::kInt8: case Kind::kUInt8: return 1;
    case Kind::kInt16: case Kind::kUInt16: return 2;
    case Kind::kInt32: case Kind::kUInt32: case Kind::kFloat32: case Kind::kEnum: return 4;
    case Kind::kInt64: case Kind::kUInt64: case Kind::kFloat64: return 8;
    case Kind::kString: case Kind::kSequence: case Kind::kStruct: case Kind::kArray: return 0;
  }
  return 0;
}

namespace {

struct Token {
  enum Type { kIdent, kNumber, kPunct, kString, kEnd } type = kEnd;
  std::string text;
  int line = 0;
};

// Splits IDL into tokens; comments and preprocessor lines are dropped here.
bool Tokenize(std::string_view s, std::vector<Token>* out, std::string* error) {
  int line = 1;
  bool line_start = true;
  size_t i = 0;
  while (i < s.size()) {
    const char c = s[i];
    if (c == '\n') { ++line; line_start = true; ++i; continue; }
    if (std::isspace(static_cast<unsigned char>(c))) { ++i; continue; }
    if (line_start && c == '#') {
      while (i < s.size() && s[i] != '\n') ++i;
      continue;
    }
    line_start = false;
    if (c == '/' && i + 1 < s.size() && s[i + 1] == '/') {
      while (i < s.size() && s[i] != '\n') ++i;
      continue;
    }
    if (c == '/' && i + 1 < s.size() && s[i + 1] == '*') {
      const size_t end = s.find("*/", i + 2);
      if (end == std::string_view::npos) {
        *error = "line " + std::to_string(line) + ": unterminated comment";
        return false;
      }
      for (size_t k = i; k < end; ++k) line += s[k] == '\n';
      i = end + 2;
      continue;
    }
    Token t;
    t.line = line;
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      size_t j = i;
      while (j < s.size() && (std::isalnum(static_cast<unsigned char>(s[j])) || s[j] == '_')) ++j;
      t.type = Token::kIdent;
      t.text = std::string(s.substr(i, j - i));
      i = j;
    } else if (std::isdigit(static_cast<unsigned char>(c)) || (c == '-' && i + 1 < s.size() && std::isdigit(static_cast<unsigned char>(s[i + 1])))) {
      size_t j = i + 1;
      while (j < s.size() && (std::isalnum(static_cast<unsigned char>(s[j])) || s[j] == '.')) ++j;
      t.type = Token::kNumber;
      t.text = std::string(s.substr(i, j - i));
      i = j;
    } else if (c == '"') {
      size_t j = i + 1;
      while (j < s.size() && s[j] != '"' && s[j] != '\n') ++j;
      if (j >= s.size() || s[j] != '"') {
        *error = "line " + std::to_string(line) + ": unterminated string";
        return false;
      }
      t.type = Token::kString;
      t.text = std::string(s.substr(i + 1, j - i - 1));
      i = j + 1;
    } else if (c == ':' && i + 1 < s.size() && s[i + 1] == ':') {
      t.type = Token::kPunct;
      t.text = "::";
      i += 2;
    } else if (std::string_view("{}<>;,=@()[]:").find(c) != std::string_view::npos) {
      t.type = Token::kPunct;
      t.text = std::string(1, c);
      ++i;
    } else {
      *error = "line " + std::to_string(line) + ": unexpected character '" + std::string(1, c) + "'";
      return false;
    }
    out->push_back(std::move(t));
  }
  Token end;
  end.line = line;
  out->push_back(end);
  return true;
}

}  // namespace

class Parser {
 public:
  Parser(std::vector<Token> tokens, Schema* schema) : t_(std::move(tokens)), schema_(schema) {}

  bool Run(std::string* error) {
    while (Peek().type != Token::kEnd) {
      if (!Definition()) break;
    }
    if (!error_.empty()) {
      *error = error_;
      return false;
    }
    return true;
  }

 private:
  const Token& Peek(size_t ahead = 0) const { return t_[std::min(pos_ + ahead, t_.size() - 1)]; }
  const Token& Next() { const Token& t = Peek(); if (pos_ < t_.size() - 1) ++pos_; return t; }
  bool Fail(const std::string& what) {
    if (error_.empty()) error_ = "line " + std::to_string(Peek().line) + ": " + what;
    return false;
  }
  bool Expect(std::string_view punct) {
    if (Peek().type == Token::kPunct && Peek().text == punct) { Next(); return true; }
    return Fail("expected '" + std::string(punct) + "', found '" + Peek().text + "'");
  }
  bool Accept(std::string_view punct) {
    if (Peek().type == Token::kPunct && Peek().text == punct) { Next(); return true; }
    return false;
  }
  bool Ident(std::string* out) {
    if (Peek().type != Token::kIdent) return Fail("expected a name, found '" + Peek().text + "'");
    *out = Next().text;
    return true;
  }
  std::string Scoped(const std::string& name) const {
    std::string s;
    for (const auto& m : scope_) s += m + "::";
    return s + name;
  }

  bool Definition() {
    // Annotations before a definition (e.g. @topic, @final) carry nothing this decoder needs.
    while (Accept("@")) {
      std::string ignored;
      if (!Ident(&ignored) || !SkipAnnotationArgs()) return false;
    }
    const Token& t = Peek();
    if (t.type == Token::kPunct && t.text == "}") {
      if (scope_.empty()) return Fail("unmatched '}'");
      Next();
      scope_.pop_back();
      return Expect(";");
    }
    if (t.type != Token::kIdent) return Fail("expected a definition, found '" + t.text + "'");
    if (t.text == "module") {
      Next();
      std::string name;
      if (!Ident(&name) || !Expect("{")) return false;
      scope_.push_back(name);
      return true;
    }
    if (t.text == "struct") return Struct();
    if (t.text == "enum") return Enum();
    if (t.text == "const") return Const();
    return Fail("'" + t.text + "' is not supported (modules, structs, enums and constants only)");
  }

  bool SkipAnnotationArgs() {
    if (!Accept("(")) return true;
    int depth = 1;
    while (depth > 0) {
      if (Peek().type == Token::kEnd) return Fail("unterminated annotation");
      const Token& n = Next();
      if (n.type == Token::kPunct && n.text == "(") ++depth;
      if (n.type == Token::kPunct && n.text == ")") --depth;
    }
    return true;
  }

  bool Const() {
    Next();
    // const <type> NAME = value; the value is documentation for tools, not needed to decode.
    while (Peek().type != Token::kEnd && !(Peek().type == Token::kPunct && Peek().text == ";")) Next();
    return Expect(";");
  }

  bool Enum() {
    Next();
    EnumDef e;
    std::string name;
    if (!Ident(&name) || !Expect("{")) return false;
    e.name = Scoped(name);
    while (true) {
      while (Accept("@")) {
        std::string ignored;
        if (!Ident(&ignored) || !SkipAnnotationArgs()) return false;
      }
      std::string v;
      if (!Ident(&v)) return false;
      e.enumerators.push_back(v);
      if (Accept(",")) continue;
      if (!Expect("}")) return false;
      break;
    }
    if (!Expect(";")) return false;
    if (Defined(e.name)) return Fail("'" + e.name + "' is defined twice");
    schema_->enums_[e.name] = std::move(e);
    return true;
  }

  bool Defined(const std::string& scoped) const {
    return schema_->structs_.count(scoped) || schema_->enums_.count(scoped);
  }

  bool Struct() {
    Next();
    StructDef s;
    std::string name;
    if (!Ident(&name)) return false;
    if (Peek().type == Token::kPunct && Peek().text == ":") return Fail("struct inheritance is not supported");
    if (Accept(";")) return Fail("forward declarations are not supported");
    if (!Expect("{")) return false;
    s.name = Scoped(name);
    while (!Accept("}")) {
      Field f;
      while (Accept("@")) {
        std::string annotation;
        if (!Ident(&annotation) || !SkipAnnotationArgs()) return false;
        if (annotation == "key") f.key = true;
      }
      if (!Type(&f.type)) return false;
      if (!Ident(&f.name)) return false;
      if (!Dimensions(&f.type)) return false;
      if (!Expect(";")) return false;
      for (const auto& other : s.fields) {
        if (other.name == f.name) return Fail("field '" + f.name + "' appears twice in " + s.name);
      }
      s.fields.push_back(std::move(f));
    }
    if (!Expect(";")) return false;
    if (s.fields.empty()) return Fail("struct " + s.name + " has no fields");
    if (Defined(s.name)) return Fail("'" + s.name + "' is defined twice");
    schema_->structs_[s.name] = std::move(s);
    return true;
  }

  // `name[N][M]` after a field's name: an array of N arrays of M elements (the first dimension
  // is the outermost, as in C and IDL). A dimension must be a literal: mnemo's IDL has no
  // constants in array sizes, so a name there is refused rather than looked up.
  bool Dimensions(TypeRef* type) {
    std::vector<uint32_t> dims;
    while (Accept("[")) {
      uint32_t n = 0;
      if (!Bound(&n) || !Expect("]")) return false;
      dims.push_back(n);
    }
    for (auto it = dims.rbegin(); it != dims.rend(); ++it) {
      auto element = std::make_shared<TypeRef>(std::move(*type));
      *type = TypeRef();
      type->kind = Kind::kArray;
      type->bound = *it;
      type->element = std::move(element);
    }
    return true;
  }

  bool Bound(uint32_t* bound) {
    if (Peek().type != Token::kNumber) return Fail("expected a bound, found '" + Peek().text + "'");
    const std::string& text = Next().text;
    char* end = nullptr;
    const unsigned long long v = std::strtoull(text.c_str(), &end, 10);
    if (*end != '\0' || v == 0 || v > 0xffffffffULL) return Fail("bad bound '" + text + "'");
    *bound = static_cast<uint32_t>(v);
    return true;
  }

  bool Type(TypeRef* out) {
    std::string word;
    const bool absolute = Accept("::");
    if (!Ident(&word)) return false;
    static const std::map<std::string, Kind, std::less<>> kPrimitives = {
        {"boolean", Kind::kBool}, {"octet", Kind::kOctet}, {"char", Kind::kChar}, {"int8", Kind::kInt8},
        {"uint8", Kind::kUInt8}, {"int16", Kind::kInt16}, {"uint16", Kind::kUInt16}, {"short", Kind::kInt16},
        {"int32", Kind::kInt32}, {"uint32", Kind::kUInt32}, {"int64", Kind::kInt64}, {"uint64", Kind::kUInt64},
        {"float", Kind::kFloat32}, {"double", Kind::kFloat64}};
    if (auto it = kPrimitives.find(word); it != kPrimitives.end()) {
      out->kind = it->second;
      return true;
    }
    if (word == "long") {
      out->kind = Kind::kInt32;
      if (Peek().type == Token::kIdent && Peek().text == "long") { Next(); out->kind = Kind::kInt64; }
      return true;
    }
    if (word == "unsigned") {
      std::string w2;
      if (!Ident(&w2)) return false;
      if (w2 == "short") { out->kind = Kind::kUInt16; return true; }
      if (w2 != "long") return Fail("'unsigned " + w2 + "' is not a type");
      out->kind = Kind::kUInt32;
      if (Peek().type == Token::kIdent && Peek().text == "long") { Next(); out->kind = Kind::kUInt64; }
      return true;
    }
    if (word == "string") {
      out->kind = Kind::kString;
      if (Accept("<")) return Bound(&out->bound) && Expect(">");
      return true;
    }
    if (word == "sequence") {
      out->kind = Kind::kSequence;
      auto element = std::make_shared<TypeRef>();
      if (!Expect("<") || !Type(element.get())) return false;
      if (Accept(",") && !Bound(&out->bound)) return false;
      out->element = std::move(element);
      return Expect(">");
    }
    // A named type: scoped ("a::B", "::a::B") or relative to the enclosing modules, innermost first.
    std::string name = word;
    while (Accept("::")) {
      std::string part;
      if (!Ident(&part)) return false;
      name += "::" + part;
    }
    std::vector<std::string> candidates;
    if (!absolute) {
      for (size_t depth = scope_.size(); depth > 0; --depth) {
        std::string prefix;
        for (size_t k = 0; k < depth; ++k) prefix += scope_[k] + "::";
        candidates.push_back(prefix + name);
      }
    }
    candidates.push_back(name);
    for (const auto& c : candidates) {
      if (schema_->structs_.count(c)) {
        out->kind = Kind::kStruct;
        out->name = c;
        return true;
      }
      if (schema_->enums_.count(c)) {
        out->kind = Kind::kEnum;
        out->name = c;
        return true;
      }
    }
    return Fail("unknown type '" + name + "' (types must be defined before use)");
  }

  std::vector<Token> t_;
  size_t pos_ = 0;
  Schema* schema_;
  std::vector<std::string> scope_;
  std::string error_;
};

bool Schema::Parse(std::string_view text, Schema* out, std::string* error) {
  *out = Schema();
  std::vector<Token> tokens;
  if (!Tokenize(text, &tokens, error)) return false;
  Parser parser(std::move(tokens), out);
  return parser.Run(error);
}

namespace {
std::string_view StripGlobal(std::string_view name) {
  if (name.substr(0, 2) == "::") name.remove_prefix(2);
  return name;
}
}  // namespace

const StructDef* Schema::FindStruct(std::string_view name) const {
  auto it = structs_.find(StripGlobal(name));
  return it == structs_.end() ? nullptr : &it->second;
}

const EnumDef* Schema::FindEnum(std::string_view name) const {
  auto it = enums_.find(StripGlobal(name));
  return it == enums_.end() ? nullptr : &it->second;
}

}  // namespace mnemo::idl
