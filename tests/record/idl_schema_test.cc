// The IDL subset parser and the schema-driven CDR decoder that `mnemo echo`, `hz` and recordings
// rely on: mnemo's own IDL parses, what is outside the subset is refused with its line, and
// hostile payloads are refused with where, never read past.
#include <cstring>

#include <gtest/gtest.h>

#include "idl/builtin.h"
#include "idl/cdr_json.h"
#include "idl/schema.h"

namespace mnemo::idl {
namespace {

TEST(IdlSchema, EveryTopicTypeOfMnemoParses) {
  const Schema& s = BuiltinSchema();
  for (const char* type : {"mnemo::msg::Health", "mnemo::msg::Frame", "mnemo::msg::CompressedFrame",
                           "mnemo::msg::MemoryState", "mnemo::msg::TaskStatus", "mnemo::msg::TypeDescription",
                           "mnemo::msg::EpisodeRecord"}) {
    EXPECT_NE(s.FindStruct(type), nullptr) << type;
    EXPECT_NE(s.FindStruct(std::string("::") + type), nullptr) << type;
  }
  const StructDef* health = s.FindStruct("mnemo::msg::Health");
  ASSERT_NE(health, nullptr);
  ASSERT_GE(health->fields.size(), 3u);
  EXPECT_TRUE(health->fields[0].key);
  EXPECT_EQ(health->fields[2].type.kind, Kind::kEnum);
  EXPECT_EQ(health->fields[2].type.name, "mnemo::msg::ServiceState");
}

TEST(IdlSchema, EachTypesTextStandsAlone) {
  // What a recording embeds must parse without the other files (MCAP readers follow no #include).
  for (const char* type : {"mnemo::msg::Health", "mnemo::msg::MemoryState", "mnemo::msg::CompressedFrame", "mnemo::msg::PlainFrame"}) {
    const std::string text = BuiltinSchemaText(type);
    ASSERT_FALSE(text.empty()) << type;
    EXPECT_EQ(text.find("#include"), std::string::npos);
    Schema s;
    std::string error;
    ASSERT_TRUE(Schema::Parse(text, &s, &error)) << type << ": " << error;
    EXPECT_NE(s.FindStruct(type), nullptr);
  }
  EXPECT_TRUE(BuiltinSchemaText("mnemo::msg::NoSuchType").empty());
}

TEST(IdlSchema, RefusesWhatItDoesNotUnderstandWithTheLine) {
  struct Case {
    const char* text;
    const char* expect;
  };
  const Case cases[] = {
      {"module a {\n struct S {\n  long x[N];\n };\n};", "line 3"},  // a size must be a literal
      {"module a {\n struct S {\n  long x[0];\n };\n};", "line 3"},
      {"module a {\n struct S {\n  long x[3;\n };\n};", "line 3"},
      {"module a {\n union U switch (long) { case 1: long x; };\n};", "line 2"},
      {"module a {\n typedef long T;\n};", "line 2"},
      {"module a {\n struct S {\n  Unknown u;\n };\n};", "Unknown"},
      {"module a {\n struct S {\n  long x;\n", "line"},
      {"/* never closed", "unterminated comment"},
  };
  for (const auto& c : cases) {
    Schema s;
    std::string error;
    EXPECT_FALSE(Schema::Parse(c.text, &s, &error)) << c.text;
    EXPECT_NE(error.find(c.expect), std::string::npos) << c.text << " -> " << error;
  }
}

// Fixed-size arrays (PlainFrame's pixels and ids): the first size is the outermost, as in C.
TEST(IdlSchema, ReadsFixedArraysOuterSizeFirst) {
  Schema s;
  std::string error;
  ASSERT_TRUE(Schema::Parse("module a { struct P { long x; }; struct S { char id[8]; P ps[2]; octet m[2][3]; }; };", &s, &error))
      << error;
  const StructDef* def = s.FindStruct("a::S");
  ASSERT_NE(def, nullptr);
  ASSERT_EQ(def->fields.size(), 3u);
  EXPECT_EQ(def->fields[0].type.kind, Kind::kArray);
  EXPECT_EQ(def->fields[0].type.bound, 8u);
  EXPECT_EQ(def->fields[0].type.element->kind, Kind::kChar);
  EXPECT_EQ(def->fields[1].type.element->name, "a::P");
  const TypeRef& m = def->fields[2].type;
  ASSERT_EQ(m.kind, Kind::kArray);
  EXPECT_EQ(m.bound, 2u);
  ASSERT_EQ(m.element->kind, Kind::kArray);
  EXPECT_EQ(m.element->bound, 3u);
  EXPECT_EQ(m.element->element->kind, Kind::kOctet);
  // On the wire: no counts, 8 chars, two longs, six octets. A char array reads as its text up
  // to the first NUL; a full one (no NUL) as all of it.
  const uint8_t cdr[] = {0, 1, 0, 0,  'r', 'o', 'b', 'o', 't', 0, 'x', 'y',  7, 0, 0, 0,  9, 0, 0, 0,  1, 2, 3, 4, 5, 6};
  nlohmann::json j;
  ASSERT_TRUE(DecodeCdr(s, "a::S", cdr, sizeof cdr, {}, &j, &error)) << error;
  EXPECT_EQ(j["id"], "robot");
  EXPECT_EQ(j["ps"][1]["x"], 9);
  EXPECT_EQ(j["m"][1], "BAUG");  // octets in base64: 4, 5, 6
  uint8_t full[sizeof cdr];
  std::memcpy(full, cdr, sizeof cdr);
  full[9] = 'z';
  ASSERT_TRUE(DecodeCdr(s, "a::S", full, sizeof full, {}, &j, &error)) << error;
  EXPECT_EQ(j["id"], "robotzxy");
  EXPECT_FALSE(DecodeCdr(s, "a::S", cdr, sizeof cdr - 1, {}, &j, &error));  // one octet short
}

TEST(IdlSchema, ResolvesNamesInTheInnermostScopeFirst) {
  Schema s;
  std::string error;
  ASSERT_TRUE(Schema::Parse("module a { struct P { long x; }; module b { struct P { double y; };"
                            " struct S { P p; ::a::P q; }; }; };",
                            &s, &error))
      << error;
  const StructDef* def = s.FindStruct("a::b::S");
  ASSERT_NE(def, nullptr);
  EXPECT_EQ(def->fields[0].type.name, "a::b::P");
  EXPECT_EQ(def->fields[1].type.name, "a::P");
}

// A little-endian XCDR1 payload built by hand, so the decoder is checked against the format, not
// against itself. (tests/dds checks it against Fast CDR's output too.)
class Payload {
 public:
  Payload() { bytes_ = {0x00, 0x01, 0x00, 0x00}; }  // CDR_LE
  Payload& U8(uint8_t v) { return Put(&v, 1, 1); }
  Payload& U32(uint32_t v) { return Put(&v, 4, 4); }
  Payload& I64(int64_t v) { return Put(&v, 8, 8); }
  Payload& F64(double v) { return Put(&v, 8, 8); }
  Payload& Str(const std::string& s) {
    U32(static_cast<uint32_t>(s.size() + 1));
    for (char c : s) bytes_.push_back(static_cast<uint8_t>(c));
    bytes_.push_back(0);
    return *this;
  }
  std::vector<uint8_t>& bytes() { return bytes_; }

 private:
  Payload& Put(const void* v, size_t n, size_t align) {
    while ((bytes_.size() - 4) % align) bytes_.push_back(0);
    const auto* p = static_cast<const uint8_t*>(v);
    bytes_.insert(bytes_.end(), p, p + n);
    return *this;
  }
  std::vector<uint8_t> bytes_;
};

Payload HealthPayload() {
  Payload p;
  p.Str("memory").Str("memory@h:1").U32(1).Str("0.1").I64(12).U32(500).F64(3.5);
  p.U32(1).Str("frames").I64(42);  // counters
  p.Str("");                       // last_error
  p.Str("robot_0");                // robot_id
  return p;
}

TEST(CdrJson, DecodesAHandBuiltHealthSample) {
  auto p = HealthPayload();
  nlohmann::json j;
  std::string error;
  ASSERT_TRUE(DecodeCdr(BuiltinSchema(), "mnemo::msg::Health", p.bytes().data(), p.bytes().size(), {}, &j, &error))
      << error;
  EXPECT_EQ(j["service"], "memory");
  EXPECT_EQ(j["state"], "SERVICE_RUNNING");
  EXPECT_EQ(j["stamp"]["sec"], 12);
  EXPECT_EQ(j["stamp"]["nanosec"], 500);
  EXPECT_DOUBLE_EQ(j["uptime_s"].get<double>(), 3.5);
  ASSERT_EQ(j["counters"].size(), 1u);
  EXPECT_EQ(j["counters"][0]["name"], "frames");
  EXPECT_EQ(j["counters"][0]["value"], 42);
  EXPECT_EQ(j["robot_id"], "robot_0");
  DecodeOptions numbers;
  numbers.enum_names = false;
  ASSERT_TRUE(DecodeCdr(BuiltinSchema(), "mnemo::msg::Health", p.bytes().data(), p.bytes().size(), numbers, &j,
                        &error));
  EXPECT_EQ(j["state"], 1);
}

TEST(CdrJson, RefusesEveryTruncationOfAValidSample) {
  auto p = HealthPayload();
  // Any cut that removes real data is an error (a cut inside the final 4-byte pad would not be).
  const size_t data_end = p.bytes().size();
  for (size_t n = 0; n + 1 < data_end; ++n) {
    nlohmann::json j;
    std::string error;
    EXPECT_FALSE(DecodeCdr(BuiltinSchema(), "mnemo::msg::Health", p.bytes().data(), n, {}, &j, &error)) << n;
    EXPECT_FALSE(error.empty());
  }
}

TEST(CdrJson, RefusesHostileCountsEnumsAndHeaders) {
  std::string error;
  nlohmann::json j;
  {
    Payload p;  // a string "length" of 4 GB
    p.U32(0xFFFFFFF0u);
    EXPECT_FALSE(DecodeCdr(BuiltinSchema(), "mnemo::msg::Health", p.bytes().data(), p.bytes().size(), {}, &j, &error));
    EXPECT_NE(error.find("service"), std::string::npos) << error;
  }
  {
    auto p = HealthPayload();
    p.bytes()[4 + 4 + 7 + 1 + 4 + 11 + 1] = 9;  // state: enumerator 9 of 4
    EXPECT_FALSE(DecodeCdr(BuiltinSchema(), "mnemo::msg::Health", p.bytes().data(), p.bytes().size(), {}, &j, &error));
    EXPECT_NE(error.find("state"), std::string::npos) << error;
  }
  {
    auto p = HealthPayload();
    p.bytes()[1] = 0x07;  // not a plain CDR encapsulation
    EXPECT_FALSE(DecodeCdr(BuiltinSchema(), "mnemo::msg::Health", p.bytes().data(), p.bytes().size(), {}, &j, &error));
  }
  {
    auto p = HealthPayload();
    p.U32(7).U32(7);  // trailing bytes
    EXPECT_FALSE(DecodeCdr(BuiltinSchema(), "mnemo::msg::Health", p.bytes().data(), p.bytes().size(), {}, &j, &error));
    EXPECT_NE(error.find("left"), std::string::npos) << error;
  }
  EXPECT_FALSE(DecodeCdr(BuiltinSchema(), "mnemo::msg::Nope", nullptr, 0, {}, &j, &error));
}

TEST(CdrJson, BigEndianDecodesTheSame) {
  Payload le;
  le.Str("a").Str("b").U32(2).Str("v").I64(-3).U32(7).F64(1.25).U32(0).Str("err").Str("r");
  // The same sample big-endian: swap each value in place.
  std::vector<uint8_t> be = {0x00, 0x00, 0x00, 0x00};
  auto put32 = [&](uint32_t v) {
    while ((be.size() - 4) % 4) be.push_back(0);
    for (int i = 3; i >= 0; --i) be.push_back(static_cast<uint8_t>(v >> (8 * i)));
  };
  auto put64 = [&](uint64_t v) {
    while ((be.size() - 4) % 8) be.push_back(0);
    for (int i = 7; i >= 0; --i) be.push_back(static_cast<uint8_t>(v >> (8 * i)));
  };
  auto str = [&](const std::string& s) {
    put32(static_cast<uint32_t>(s.size() + 1));
    for (char c : s) be.push_back(static_cast<uint8_t>(c));
    be.push_back(0);
  };
  str("a"); str("b"); put32(2); str("v"); put64(static_cast<uint64_t>(int64_t{-3})); put32(7);
  double d = 1.25;
  uint64_t bits;
  std::memcpy(&bits, &d, 8);
  put64(bits); put32(0); str("err"); str("r");
  nlohmann::json a, b;
  std::string error;
  ASSERT_TRUE(DecodeCdr(BuiltinSchema(), "mnemo::msg::Health", le.bytes().data(), le.bytes().size(), {}, &a, &error))
      << error;
  ASSERT_TRUE(DecodeCdr(BuiltinSchema(), "mnemo::msg::Health", be.data(), be.size(), {}, &b, &error)) << error;
  EXPECT_EQ(a, b);
  EXPECT_EQ(b["state"], "SERVICE_DEGRADED");
  EXPECT_EQ(b["stamp"]["sec"], -3);
}

TEST(CdrJson, Base64MatchesTheRfcVectors) {
  auto b64 = [](const std::string& s) { return Base64(reinterpret_cast<const uint8_t*>(s.data()), s.size()); };
  EXPECT_EQ(b64(""), "");
  EXPECT_EQ(b64("f"), "Zg==");
  EXPECT_EQ(b64("fo"), "Zm8=");
  EXPECT_EQ(b64("foo"), "Zm9v");
  EXPECT_EQ(b64("foobar"), "Zm9vYmFy");
}

}  // namespace
}  // namespace mnemo::idl
