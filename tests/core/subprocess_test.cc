#include "core/subprocess.h"

#include <signal.h>

#include <gtest/gtest.h>

namespace mnemo {
namespace {

std::unique_ptr<Subprocess> Sh(const std::string& script) {
  Subprocess::Options o;
  o.argv = {"/bin/sh", "-c", script};
  std::string error;
  auto p = Subprocess::Start(o, &error);
  EXPECT_TRUE(p) << error;
  return p;
}

TEST(Subprocess, WaitsForReadinessLineThenStops) {
  auto p = Sh("echo starting; echo 'mnemo-ready fake domain=1'; exec sleep 60");
  std::string line;
  ASSERT_TRUE(p->WaitForLine("mnemo-ready", std::chrono::seconds(10), &line));
  EXPECT_EQ(line, "mnemo-ready fake domain=1");
  EXPECT_EQ(p->Stop(), 128 + SIGTERM);
}

TEST(Subprocess, ReportsExitCodeAndMergedOutput) {
  auto p = Sh("echo out; echo err 1>&2; exit 3");
  auto status = p->Wait(std::chrono::seconds(10));
  ASSERT_TRUE(status);
  EXPECT_EQ(*status, 3);
  const auto lines = p->Lines();
  EXPECT_NE(std::find(lines.begin(), lines.end(), "out"), lines.end());
  EXPECT_NE(std::find(lines.begin(), lines.end(), "err"), lines.end());
}

TEST(Subprocess, WaitForLineFailsWhenTheProcessExitsWithoutIt) {
  auto p = Sh("echo nothing here");
  EXPECT_FALSE(p->WaitForLine("mnemo-ready", std::chrono::seconds(10)));
}

TEST(Subprocess, MissingExecutableExits127) {
  Subprocess::Options o;
  o.argv = {"/nonexistent/binary"};
  std::string error;
  auto p = Subprocess::Start(o, &error);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->Wait(std::chrono::seconds(10)).value_or(-1), 127);
}

TEST(Subprocess, KillsAProcessThatIgnoresSigterm) {
  auto p = Sh("trap '' TERM; echo mnemo-ready; while true; do sleep 1; done");
  ASSERT_TRUE(p->WaitForLine("mnemo-ready", std::chrono::seconds(10)));
  EXPECT_EQ(p->Stop(std::chrono::milliseconds(300)), 128 + SIGKILL);
}

// A helper process spoken to over stdin and read line by line (the detector's model runner):
// what is written comes back in order, a bounded history keeps the newest lines, and writing to
// a child that exited fails instead of killing this process with SIGPIPE.
TEST(Subprocess, TalksToAChildOverStdinAndReadsItsLinesInOrder) {
  Subprocess::Options o;
  o.argv = {"/bin/cat"};
  o.pipe_stdin = true;
  o.max_lines = 4;
  std::string error;
  auto p = Subprocess::Start(o, &error);
  ASSERT_TRUE(p) << error;
  size_t cursor = 0;
  std::string line;
  for (int k = 0; k < 20; ++k) {
    const std::string text = "line " + std::to_string(k) + "\n";
    ASSERT_TRUE(p->WriteStdin(text.data(), text.size()));
    ASSERT_TRUE(p->NextLine(&cursor, &line, std::chrono::seconds(5))) << k;
    EXPECT_EQ(line, "line " + std::to_string(k));
  }
  EXPECT_LE(p->Lines().size(), 8u);  // at most twice max_lines between trims
  EXPECT_EQ(p->Lines().back(), "line 19");
  p->CloseStdin();
  EXPECT_EQ(p->Wait(std::chrono::seconds(5)).value_or(-1), 0);
  EXPECT_FALSE(p->NextLine(&cursor, &line, std::chrono::milliseconds(100)));  // output ended
}

TEST(Subprocess, WritingToAChildThatExitedFailsWithoutSigpipe) {
  Subprocess::Options o;
  o.argv = {"/bin/true"};
  o.pipe_stdin = true;
  std::string error;
  auto p = Subprocess::Start(o, &error);
  ASSERT_TRUE(p) << error;
  ASSERT_EQ(p->Wait(std::chrono::seconds(5)).value_or(-1), 0);
  const std::string big(1 << 20, 'x');  // more than a socket buffer holds
  EXPECT_FALSE(p->WriteStdin(big.data(), big.size()));
}

}  // namespace
}  // namespace mnemo
