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

}  // namespace
}  // namespace mnemo
