#pragma once
// A participant on the test process's own domain (tests that link mnemo::dds).
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "dds/participant.h"
#include "test_support.h"

namespace mnemo::test {

/// Fails the current test (and returns nullptr) when the participant cannot be made. `ros2`: ROS 2
/// naming (never from $MNEMO_ROS2: a test says which it wants).
inline std::unique_ptr<dds::Participant> TestParticipant(const std::string& name = "mnemo/test", bool ros2 = false) {
  dds::ParticipantOptions o;
  o.domain_id = TestDomain();
  o.name = name;
  o.ros2 = ros2;
  o.ros2_from_env = false;
  std::string error;
  auto p = dds::Participant::Create(o, &error);
  EXPECT_TRUE(p) << error;
  return p;
}

}  // namespace mnemo::test
