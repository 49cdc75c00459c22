#pragma once
// A participant on the test process's own domain (tests that link mnemo::dds).
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "dds/participant.h"
#include "test_support.h"

namespace mnemo::test {

/// Fails the current test (and returns nullptr) when the participant cannot be made.
inline std::unique_ptr<dds::Participant> TestParticipant(const std::string& name = "mnemo/test") {
  dds::ParticipantOptions o;
  o.domain_id = TestDomain();
  o.name = name;
  std::string error;
  auto p = dds::Participant::Create(o, &error);
  EXPECT_TRUE(p) << error;
  return p;
}

}  // namespace mnemo::test
