// The IDL contract as compiled: frame types bounded and unkeyed (data-sharing needs both),
// per-robot state keyed by robot_id, serialization round trips.
#include <gtest/gtest.h>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "dds/skills.h"
#include "mnemo/msg/feedbackPubSubTypes.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/sensorPubSubTypes.h"
#include "mnemo/msg/trainingPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"

namespace mnemo::msg {
namespace {

template <class PST>
typename PST::type RoundTrip(const typename PST::type& in) {
  PST type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(const_cast<typename PST::type*>(&in))());
  EXPECT_TRUE(type.serialize(const_cast<typename PST::type*>(&in), &payload));
  typename PST::type out;
  EXPECT_TRUE(type.deserialize(&payload, &out));
  return out;
}

TEST(Idl, FrameIsBoundedAndUnkeyed) {
  FramePubSubType frame;
  EXPECT_TRUE(frame.is_bounded());
  EXPECT_FALSE(frame.m_isGetKeyDefined);
  // Max size covers a full 640x480 RGB + depth + mask frame.
  EXPECT_GE(frame.m_typeSize, 640u * 480u * 7u);
  CompressedFramePubSubType compressed;
  EXPECT_FALSE(compressed.is_bounded());
}

TEST(Idl, PerRobotTopicsAreKeyedByRobotId) {
  EXPECT_TRUE(RobotStatePubSubType().m_isGetKeyDefined);
  EXPECT_TRUE(StaticMapPubSubType().m_isGetKeyDefined);
  EXPECT_TRUE(MemoryStatePubSubType().m_isGetKeyDefined);
  EXPECT_TRUE(ActionPubSubType().m_isGetKeyDefined);
  EXPECT_TRUE(EpisodeAssignmentPubSubType().m_isGetKeyDefined);

  RobotStatePubSubType type;
  RobotState a, b;
  a.robot_id("r1");
  a.sim_steps(1);
  b.robot_id("r1");
  b.sim_steps(2);
  eprosima::fastrtps::rtps::InstanceHandle_t ha, hb;
  ASSERT_TRUE(type.getKey(&a, &ha));
  ASSERT_TRUE(type.getKey(&b, &hb));
  EXPECT_EQ(ha, hb);  // same robot, same instance, whatever the state
  b.robot_id("r2");
  ASSERT_TRUE(type.getKey(&b, &hb));
  EXPECT_NE(ha, hb);
}

TEST(Idl, TaskAndEpisodeRecordRoundTrip) {
  Task t;
  t.robot_id("r1");
  t.instruction("put all the forks in a drawer");
  GoalPredicate g;
  g.predicate("within");
  g.subject("Fork");
  g.target("Drawer");
  g.all(true);
  t.goals().push_back(g);
  const Task t2 = RoundTrip<TaskPubSubType>(t);
  EXPECT_EQ(t2.instruction(), t.instruction());
  ASSERT_EQ(t2.goals().size(), 1u);
  EXPECT_TRUE(t2.goals()[0].all());

  EpisodeRecord r;
  r.episode_id("e1");
  r.task(t);
  StepNode n;
  n.node_id(0);
  n.parent_node_id(-1);
  n.step_value(true);
  SkillCall c;
  c.skill(SKILL_PLACE);
  c.args({"fork_1", "within", "drawer_2"});
  Action a;
  a.calls().push_back(c);
  n.action(a);
  r.nodes().push_back(n);
  const EpisodeRecord r2 = RoundTrip<EpisodeRecordPubSubType>(r);
  ASSERT_EQ(r2.nodes().size(), 1u);
  EXPECT_EQ(r2.nodes()[0].action().calls()[0].args()[2], "drawer_2");
  EXPECT_EQ(r2.nodes()[0].parent_node_id(), -1);
}

TEST(Idl, EverySkillHasANameThatParsesBack) {
  for (int v = static_cast<int>(SKILL_NAVIGATE); v <= static_cast<int>(SKILL_DONE); ++v) {
    const char* name = dds::SkillName(static_cast<Skill>(v));
    ASSERT_NE(name, nullptr) << v;
    Skill back;
    ASSERT_TRUE(dds::ParseSkill(name, &back));
    EXPECT_EQ(back, static_cast<Skill>(v));
  }
  EXPECT_EQ(dds::SkillName(static_cast<Skill>(99)), nullptr);
  Skill s;
  EXPECT_FALSE(dds::ParseSkill("teleport", &s));
}

}  // namespace
}  // namespace mnemo::msg
