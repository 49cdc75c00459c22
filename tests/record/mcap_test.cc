// MCAP recordings as written from the specification: what is written reads back the same, the
// layout is the one the spec fixes (magic, header, footer, CRCs), corruption is caught by the CRC
// and a recording cut short by a crash yields its complete chunks. (tests/system reads one with
// the reference TypeScript reader too.)
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "record/mcap.h"

namespace mnemo::mcap {
namespace {

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/" + name + "_" + std::to_string(getpid()) + ".mcap";
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Read {
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  struct Msg {
    uint16_t channel;
    uint32_t sequence;
    uint64_t log_time, publish_time;
    std::string data;
  };
  std::vector<Msg> messages;
  ReadSummary summary;
  std::string error;
  bool ok = false;
};

Read ReadAll(const std::string& bytes, bool allow_truncated) {
  Read r;
  ReadCallbacks cb;
  cb.on_schema = [&](const Schema& s) { r.schemas.push_back(s); };
  cb.on_channel = [&](const Channel& c) { r.channels.push_back(c); };
  cb.on_message = [&](const Message& m) {
    r.messages.push_back({m.channel_id, m.sequence, m.log_time, m.publish_time,
                          std::string(reinterpret_cast<const char*>(m.data), m.size)});
    return true;
  };
  r.ok = ReadBytes(bytes, cb, allow_truncated, &r.summary, &r.error);
  return r;
}

// Writes `n` messages on two channels, with chunks small enough that there are several.
std::string WriteSample(int n, size_t chunk_size) {
  const std::string path = TempPath("sample");
  std::string error;
  WriterOptions o;
  o.chunk_size = chunk_size;
  auto w = Writer::Create(path, o, &error);
  EXPECT_TRUE(w) << error;
  const uint16_t s1 = w->AddSchema("mnemo::msg::Health", "omgidl", "module m { struct Health { long x; }; };");
  const uint16_t c1 = w->AddChannel(s1, "mnemo/health", "cdr", {{"qos", "state"}});
  const uint16_t c2 = w->AddChannel(s1, "mnemo/other", "cdr", {});
  EXPECT_EQ(s1, 1);
  EXPECT_EQ(c1, 1);
  EXPECT_EQ(c2, 2);
  for (int i = 0; i < n; ++i) {
    const std::string payload = "payload-" + std::to_string(i);
    EXPECT_TRUE(w->Write(i % 2 ? c2 : c1, static_cast<uint32_t>(i), 1000 + i, 900 + i,
                         reinterpret_cast<const uint8_t*>(payload.data()), payload.size(), &error))
        << error;
  }
  EXPECT_FALSE(w->Write(99, 0, 0, 0, nullptr, 0, &error));
  EXPECT_TRUE(w->Close(&error)) << error;
  const std::string bytes = Slurp(path);
  std::remove(path.c_str());
  return bytes;
}

TEST(Mcap, WhatIsWrittenReadsBackInOrder) {
  const std::string bytes = WriteSample(50, 256);
  const Read r = ReadAll(bytes, false);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_TRUE(r.summary.complete);
  EXPECT_EQ(r.summary.library, "mnemo");
  EXPECT_EQ(r.summary.messages, 50u);
  EXPECT_GT(r.summary.chunks, 2u);
  ASSERT_EQ(r.schemas.size(), 1u);
  EXPECT_EQ(r.schemas[0].encoding, "omgidl");
  ASSERT_EQ(r.channels.size(), 2u);
  EXPECT_EQ(r.channels[0].topic, "mnemo/health");
  EXPECT_EQ(r.channels[0].metadata.at("qos"), "state");
  ASSERT_EQ(r.messages.size(), 50u);
  for (int i = 0; i < 50; ++i) {
    EXPECT_EQ(r.messages[i].data, "payload-" + std::to_string(i));
    EXPECT_EQ(r.messages[i].channel, i % 2 ? 2 : 1);
    EXPECT_EQ(r.messages[i].sequence, static_cast<uint32_t>(i));
    EXPECT_EQ(r.messages[i].log_time, 1000u + i);
    EXPECT_EQ(r.messages[i].publish_time, 900u + i);
  }
}

TEST(Mcap, LayoutIsTheSpecifications) {
  const std::string bytes = WriteSample(3, 1 << 20);
  ASSERT_GT(bytes.size(), 16u + 9u + 20u);
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x89MCAP0\r\n", 8));
  EXPECT_EQ(bytes.substr(bytes.size() - 8), std::string("\x89MCAP0\r\n", 8));
  EXPECT_EQ(static_cast<uint8_t>(bytes[8]), 0x01);  // header record first
  // Footer: opcode 0x02, length 20, summary start, summary offset start, summary CRC.
  const size_t footer = bytes.size() - 8 - 9 - 20;
  EXPECT_EQ(static_cast<uint8_t>(bytes[footer]), 0x02);
  uint64_t len = 0;
  std::memcpy(&len, bytes.data() + footer + 1, 8);
  EXPECT_EQ(len, 20u);
  uint64_t summary_start = 0;
  std::memcpy(&summary_start, bytes.data() + footer + 9, 8);
  EXPECT_GT(summary_start, 8u);
  EXPECT_LT(summary_start, footer);
}

TEST(Mcap, ACorruptedByteIsCaughtByACrc) {
  const std::string good = WriteSample(20, 128);
  // Flip one byte inside every message payload in turn: each must fail with a CRC error.
  size_t checked = 0;
  for (size_t pos = good.find("payload-"); pos != std::string::npos; pos = good.find("payload-", pos + 1)) {
    std::string bad = good;
    bad[pos + 3] ^= 0x20;
    const Read r = ReadAll(bad, false);
    EXPECT_FALSE(r.ok) << "byte " << pos;
    EXPECT_NE(r.error.find("CRC"), std::string::npos) << r.error;
    ++checked;
  }
  EXPECT_GE(checked, 20u);
}

TEST(Mcap, ATruncatedRecordingYieldsItsCompleteChunksOnlyWhenAllowed) {
  const std::string good = WriteSample(40, 128);
  const Read full = ReadAll(good, false);
  ASSERT_TRUE(full.ok);
  for (size_t cut : {good.size() / 3, good.size() / 2, good.size() - 30}) {
    const std::string cut_bytes = good.substr(0, cut);
    const Read strict = ReadAll(cut_bytes, false);
    EXPECT_FALSE(strict.ok) << cut;
    EXPECT_FALSE(strict.error.empty());
    const Read lenient = ReadAll(cut_bytes, true);
    EXPECT_TRUE(lenient.ok) << cut << ": " << lenient.error;
    EXPECT_FALSE(lenient.summary.complete);
    EXPECT_LE(lenient.messages.size(), full.messages.size());
    for (size_t i = 0; i < lenient.messages.size(); ++i) EXPECT_EQ(lenient.messages[i].data, full.messages[i].data);
  }
  const Read almost = ReadAll(good.substr(0, good.size() - 30), true);
  EXPECT_EQ(almost.messages.size(), full.messages.size());  // only the summary was lost
}

TEST(Mcap, RefusesWhatIsNotARecording) {
  EXPECT_FALSE(ReadAll("", true).ok);
  EXPECT_FALSE(ReadAll("hello, not mcap at all", true).ok);
  std::string bytes = WriteSample(2, 1 << 20);
  bytes[9] = static_cast<char>(0xFF);  // header length far past the end
  const Read r = ReadAll(bytes, false);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("past"), std::string::npos) << r.error;
  std::string error;
  ReadSummary s;
  EXPECT_FALSE(ReadFile("/nonexistent/x.mcap", {}, false, &s, &error));
  EXPECT_NE(error.find("/nonexistent/x.mcap"), std::string::npos);
}

TEST(Mcap, StoppingEarlyIsNotAnError) {
  const std::string bytes = WriteSample(10, 1 << 20);
  int seen = 0;
  ReadCallbacks cb;
  cb.on_message = [&](const Message&) { return ++seen < 3; };
  ReadSummary s;
  std::string error;
  EXPECT_TRUE(ReadBytes(bytes, cb, false, &s, &error)) << error;
  EXPECT_EQ(seen, 3);
}

}  // namespace
}  // namespace mnemo::mcap
