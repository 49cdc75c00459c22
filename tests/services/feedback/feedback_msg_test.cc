// The feedback service's conversions: a planned step into its record, a stored record into the
// message the trainer reads. Nothing a step said may be lost or renamed on the way.
#include "feedback_msg.h"

#include <gtest/gtest.h>

#include "dds/skills.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"

namespace mnemo::feedback {
namespace {

msg::Action PlacingStep() {
  msg::Action a;
  a.robot_id("robot_0");
  a.episode_id("e1");
  a.action_id("a3");
  a.program("navigate(\"table_2\"); place(\"mug_7\", \"on\", \"table_2\")");
  a.policy_version(5);
  a.planned_distance_m(3.25);
  msg::SkillCall nav;
  nav.skill(msg::SKILL_NAVIGATE);
  nav.args({"table_2"});
  nav.has_target_position(true);
  nav.target_position().x(1.5);
  nav.target_position().y(-2);
  nav.target_position().z(0.75);
  msg::SkillCall place;
  place.skill(msg::SKILL_PLACE);
  place.args({"mug_7", "on", "table_2"});
  a.calls({nav, place});
  msg::GoalPredicate g;
  g.predicate("on");
  g.subject("mug_7");
  g.target("table_2");
  a.target_state({g});
  return a;
}

TEST(FeedbackMsg, AStepKeepsItsCallsTargetsAndPolicyInItsRecord) {
  const records::StepRecord s = ToRecord(PlacingStep());
  EXPECT_EQ(s.action_id(), "a3");
  EXPECT_EQ(s.policy_version(), 5u);
  EXPECT_EQ(s.planned_distance_m(), 3.25);
  ASSERT_EQ(s.calls_size(), 2);
  EXPECT_EQ(s.calls(0).skill(), "navigate");
  EXPECT_TRUE(s.calls(0).has_target_position());
  EXPECT_EQ(s.calls(0).target_y(), -2);
  EXPECT_EQ(s.calls(1).skill(), "place");
  ASSERT_EQ(s.calls(1).args_size(), 3);
  EXPECT_EQ(s.calls(1).args(1), "on");
  EXPECT_FALSE(s.calls(1).has_target_position());
  ASSERT_EQ(s.target_state_size(), 1);
  EXPECT_EQ(s.target_state(0).subject(), "mug_7");
}

TEST(FeedbackMsg, AStoredRecordIsItsTreeAndItsOwnBytes) {
  records::EpisodeRecord r;
  r.set_episode_id("e1");
  r.set_robot_id("robot_0");
  r.set_task_id("t1");
  r.set_instruction("Move the mug to the table.");
  r.set_policy_version(5);
  auto* goal = r.add_goals();
  goal->set_predicate("on");
  goal->set_subject("Mug");
  goal->set_target("DiningTable");
  records::StepRecord s = ToRecord(PlacingStep());
  s.set_node_id(0);
  s.set_parent_node_id(-1);
  s.set_executed(false);
  s.set_calls_executed(1);
  s.set_failure_reason("place: the hand is empty");
  s.set_step_value(false);
  *r.add_steps() = s;
  r.mutable_outcome()->set_success(false);
  r.mutable_outcome()->set_percent_complete(0.5);
  const msg::EpisodeRecord m = ToMsg(r);
  EXPECT_EQ(m.episode_id(), "e1");
  EXPECT_EQ(m.task().instruction(), "Move the mug to the table.");
  ASSERT_EQ(m.task().goals().size(), 1u);
  EXPECT_EQ(m.task().goals()[0].target(), "DiningTable");
  ASSERT_EQ(m.nodes().size(), 1u);
  const auto& n = m.nodes()[0];
  EXPECT_EQ(n.parent_node_id(), -1);
  ASSERT_EQ(n.action().calls().size(), 2u);
  EXPECT_EQ(n.action().calls()[0].skill(), msg::SKILL_NAVIGATE);
  EXPECT_EQ(n.action().calls()[0].target_position().z(), 0.75);
  EXPECT_EQ(n.action().calls()[1].skill(), msg::SKILL_PLACE);
  EXPECT_EQ(n.result().calls_executed(), 1u);
  EXPECT_EQ(n.result().failure_reason(), "place: the hand is empty");
  EXPECT_EQ(m.outcome().percent_complete(), 0.5);
  records::EpisodeRecord back;
  ASSERT_TRUE(back.ParseFromArray(m.record().data(), static_cast<int>(m.record().size())));
  EXPECT_EQ(back.SerializeAsString(), r.SerializeAsString());
}

TEST(FeedbackMsg, TheMemoryAfterAStepIsItsMovableObjectsOneSightingPerRelation) {
  msg::MemoryState m;
  msg::Entity table;
  table.name("table_2");
  table.category("DiningTable");
  table.is_static(true);
  msg::Entity mug;
  mug.name("mug_7");
  mug.category("Mug");
  mug.observations(4);
  mug.confidence(0.75f);
  msg::EntityRelation on;
  on.predicate("on");
  on.target("table_2");
  mug.relations({on});
  msg::Entity apple;  // in the hand: no relation
  apple.name("apple_1");
  apple.category("Apple");
  apple.state("held");
  msg::Entity lost;  // neither held nor anywhere: nothing to say of it
  lost.name("cup_3");
  lost.category("Cup");
  m.entities({table, mug, apple, lost});
  const auto seen = SightingsOf(m);
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[0].name(), "mug_7");
  EXPECT_EQ(seen[0].relation(), "on");
  EXPECT_EQ(seen[0].target(), "table_2");
  EXPECT_EQ(seen[0].observations(), 4u);
  EXPECT_FLOAT_EQ(seen[0].confidence(), 0.75f);
  EXPECT_EQ(seen[1].name(), "apple_1");
  EXPECT_EQ(seen[1].state(), "held");
  EXPECT_TRUE(seen[1].relation().empty());
}

TEST(FeedbackMsg, FurnitureKeepsItsRoomsTypeAndAnUnlistedRoomIsARoom) {
  msg::StaticMap m;
  msg::Room kitchen;
  kitchen.id("room_0");
  kitchen.type(msg::ROOM_KITCHEN);
  m.rooms({kitchen});
  msg::Furniture counter, sofa;
  counter.id("counter_top_3");
  counter.type("CounterTop");
  counter.room_id("room_0");
  sofa.id("sofa_1");
  sofa.type("Sofa");
  sofa.room_id("room_9");
  m.furniture({counter, sofa});
  const auto f = FurnitureOf(m);
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f[0].type(), "CounterTop");
  EXPECT_EQ(f[0].room_type(), dds::RoomTypeName(msg::ROOM_KITCHEN));
  EXPECT_EQ(f[1].room_type(), "room");
}

}  // namespace
}  // namespace mnemo::feedback
