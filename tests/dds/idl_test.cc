// The IDL contract as compiled: frame types bounded and unkeyed (data-sharing needs both),
// per-robot state keyed by robot_id, serialization round trips.
#include <cstring>
#include <memory>
#include <new>
#include <vector>

#include <gtest/gtest.h>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "dds/plain_frame.h"
#include "dds/raw_type.h"
#include "dds/skills.h"
#include "idl/builtin.h"
#include "idl/cdr_json.h"
#include "mnemo/msg/healthPubSubTypes.h"
#include "mnemo/msg/feedbackPubSubTypes.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/plain_framePubSubTypes.h"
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

// A lent sample is handed to copying and remote readers as its bytes: the C++ layout of a
// PlainFrame must be its CDR, byte for byte, or they would read shifted fields.
TEST(Idl, PlainFrameInMemoryIsItsOwnCdr) {
  PlainFramePubSubType type;
  EXPECT_TRUE(type.is_plain());
  EXPECT_TRUE(type.is_bounded());
  EXPECT_FALSE(type.m_isGetKeyDefined);
  EXPECT_EQ(type.m_typeSize, sizeof(PlainFrame) + 4);  // 4: the encapsulation header
  // Built in zeroed memory, so that padding (there should be none) compares as zero.
  std::vector<uint8_t> memory(sizeof(PlainFrame), 0);
  auto* f = new (memory.data()) PlainFrame();
  msg::Time stamp;
  stamp.sec(1700000000);
  stamp.nanosec(123456789);
  f->stamp(stamp);
  f->seq(0x0102030405060708ull);
  f->world_T_camera().position().x(1.5);
  f->world_T_camera().orientation().w(-0.25);
  f->intrinsics().width(640);
  f->intrinsics().height(480);
  f->intrinsics().fx(525.5);
  f->intrinsics().depth_scale(0.001);
  std::memcpy(f->robot_id().data(), "robot_7", 7);
  std::memcpy(f->episode_id().data(), "ep-42", 5);
  std::memcpy(f->color_encoding().data(), "rgb8", 4);
  std::memcpy(f->depth_encoding().data(), "16UC1", 5);
  f->color_bytes(921600);
  f->depth_bytes(614400);
  f->mask_bytes(614400);
  f->detection_count(128);
  for (size_t i = 0; i < f->color().size(); ++i) f->color()[i] = static_cast<uint8_t>(i * 13 + 1);
  for (size_t i = 0; i < f->depth().size(); ++i) f->depth()[i] = static_cast<uint8_t>(i * 7 + 3);
  for (size_t i = 0; i < f->mask().size(); ++i) f->mask()[i] = static_cast<uint8_t>(i * 5 + 2);
  for (size_t k = 0; k < f->detections().size(); ++k) {
    auto& d = f->detections()[k];
    d.label()[0] = static_cast<char>('a' + k % 26);
    d.score(0.5f + k);
    d.u_min(static_cast<uint16_t>(k));
    d.v_max(static_cast<uint16_t>(1000 + k));
    d.mask_value(static_cast<uint16_t>(k + 1));
    d.reserved(0xbeef);
  }
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.m_typeSize);
  ASSERT_TRUE(type.serialize(f, &payload));
  ASSERT_EQ(payload.length, sizeof(PlainFrame) + 4);
  EXPECT_EQ(std::memcmp(payload.data + 4, memory.data(), sizeof(PlainFrame)), 0);
  // And back: a copying reader's deserialization gives the same frame.
  auto back = std::make_unique<PlainFrame>();
  ASSERT_TRUE(type.deserialize(&payload, back.get()));
  EXPECT_TRUE(*back == *f);
  f->~PlainFrame();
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

// The schema-driven decoder (mnemo echo, recordings) against what Fast CDR really writes: the
// generated serializer's alignment, padding and enum widths, sample by sample.
template <class PST>
nlohmann::json DecodeGenerated(const typename PST::type& in, const char* type_name, const idl::DecodeOptions& o = {}) {
  PST type;
  auto* sample = const_cast<typename PST::type*>(&in);
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(sample)());
  EXPECT_TRUE(type.serialize(sample, &payload));
  nlohmann::json j;
  std::string error;
  EXPECT_TRUE(idl::DecodeCdr(idl::BuiltinSchema(), type_name, payload.data, payload.length, o, &j, &error))
      << type_name << ": " << error;
  return j;
}

TEST(Idl, SchemaDecoderReadsWhatFastCdrWrites) {
  Health h;
  h.service("memory");
  h.instance("memory@host:7");
  h.state(SERVICE_DEGRADED);
  h.stamp().sec(1700000000);
  h.stamp().nanosec(123);
  h.uptime_s(2.5);
  Counter c;
  c.name("frames_in");
  c.value(-5);
  h.counters().push_back(c);
  h.last_error("late");
  auto j = DecodeGenerated<HealthPubSubType>(h, "mnemo::msg::Health");
  EXPECT_EQ(j["instance"], "memory@host:7");
  EXPECT_EQ(j["state"], "SERVICE_DEGRADED");
  EXPECT_EQ(j["stamp"]["sec"], 1700000000);
  EXPECT_EQ(j["counters"][0]["value"], -5);
  EXPECT_EQ(j["last_error"], "late");

  MemoryState m;
  m.robot_id("r1");
  m.version(9);
  m.frame_seq(77);
  for (int i = 0; i < 3; ++i) {
    Entity e;
    e.id(static_cast<uint32_t>(i));
    e.name("mug_" + std::to_string(i));
    e.centroid().x(0.5 * i);
    e.centroid().z(0.75);
    EntityRelation r;
    r.predicate("on");
    r.target("table_1");
    if (i == 1) e.relations().push_back(r);
    e.is_static(i == 2);
    e.observations(3);
    m.entities().push_back(e);
  }
  j = DecodeGenerated<MemoryStatePubSubType>(m, "mnemo::msg::MemoryState");
  ASSERT_EQ(j["entities"].size(), 3u);
  EXPECT_EQ(j["version"], 9);
  EXPECT_EQ(j["entities"][2]["name"], "mug_2");
  EXPECT_DOUBLE_EQ(j["entities"][2]["centroid"]["x"].get<double>(), 1.0);
  EXPECT_EQ(j["entities"][1]["relations"][0]["target"], "table_1");
  EXPECT_EQ(j["entities"][2]["is_static"], true);

  TaskStatus t;
  t.robot_id("r1");
  t.task_id("t3");
  t.state(TASK_SUCCEEDED);
  t.planning_cycles(4);
  j = DecodeGenerated<TaskStatusPubSubType>(t, "mnemo::msg::TaskStatus");
  EXPECT_EQ(j["state"], "TASK_SUCCEEDED");
  EXPECT_EQ(j["planning_cycles"], 4);

  CompressedFrame f;
  f.robot_id("r1");
  f.seq(12);
  f.intrinsics().width(640);
  f.intrinsics().fx(525.0);
  f.color(std::vector<uint8_t>(1000, 0xAB));
  f.depth({1, 2, 3});
  Detection d;
  d.label("mug");
  d.score(0.5f);
  d.u_max(17);
  d.mask_value(3);
  f.detections().push_back(d);
  j = DecodeGenerated<CompressedFramePubSubType>(f, "mnemo::msg::CompressedFrame");
  EXPECT_EQ(j["color"]["size"], 1000);    // long blobs: their size only
  EXPECT_EQ(j["depth"], "AQID");          // short ones: base64
  EXPECT_DOUBLE_EQ(j["intrinsics"]["fx"].get<double>(), 525.0);
  EXPECT_EQ(j["detections"][0]["u_max"], 17);
  EXPECT_FLOAT_EQ(j["detections"][0]["score"].get<float>(), 0.5f);
}

Frame SmallFrame() {
  Frame f;
  f.robot_id(std::string(64, 'r'));  // fills robot_id[64]: no room for a NUL
  f.episode_id("ep-3");
  f.seq(41);
  f.stamp().sec(7);
  f.world_T_camera().position().y(-2.5);
  f.intrinsics().width(4);
  f.intrinsics().height(2);
  f.intrinsics().fx(100);
  f.intrinsics().depth_scale(0.001);
  f.color_encoding("rgb8");
  f.depth_encoding("16UC1");
  for (int i = 0; i < 4 * 2 * 3; ++i) f.color().push_back(static_cast<uint8_t>(i + 1));
  for (int i = 0; i < 4 * 2 * 2; ++i) f.depth().push_back(static_cast<uint8_t>(200 - i));
  for (int i = 0; i < 4 * 2 * 2; ++i) f.mask().push_back(static_cast<uint8_t>(i % 3));
  for (int k = 0; k < 2; ++k) {
    Detection d;
    d.label(k == 0 ? "mug" : std::string(48, 'l'));
    d.score(0.25f * (k + 1));
    d.u_max(3);
    d.v_max(1);
    d.mask_value(static_cast<uint16_t>(k + 1));
    f.detections().push_back(d);
  }
  return f;
}

// The lent form carries a frame both ways, whatever an earlier sample left in the slot; the
// reader takes colour only when asked, and a length past its array is refused, not read.
TEST(PlainFrame, CarriesAFrameThereAndBackAndRefusesLengthsPastItsArrays) {
  auto slot = std::make_unique<PlainFrame>();
  std::memset(slot.get(), 0x5a, sizeof(PlainFrame));  // an older sample's bytes
  const Frame f = SmallFrame();
  std::string why;
  ASSERT_TRUE(dds::FillPlainFrame(f, slot.get(), &why)) << why;
  EXPECT_EQ(slot->color_bytes(), 24u);
  EXPECT_EQ(slot->detection_count(), 2u);
  Frame back;
  ASSERT_TRUE(dds::FrameOfPlain(*slot, true, &back, &why)) << why;
  EXPECT_TRUE(back == f);
  ASSERT_TRUE(dds::FrameOfPlain(*slot, false, &back, &why)) << why;
  EXPECT_TRUE(back.color().empty());
  EXPECT_EQ(back.depth(), f.depth());
  EXPECT_EQ(back.detections()[1].label(), f.detections()[1].label());

  slot->detection_count(129);
  EXPECT_FALSE(dds::FrameOfPlain(*slot, false, &back, &why));
  EXPECT_NE(why.find("detection_count"), std::string::npos) << why;
  slot->detection_count(2);
  slot->depth_bytes(614401);
  EXPECT_FALSE(dds::FrameOfPlain(*slot, false, &back, &why));
  slot->depth_bytes(16);
  slot->color_bytes(921601);
  EXPECT_FALSE(dds::FrameOfPlain(*slot, false, &back, &why));  // refused even when colour is not taken
  Frame big = f;
  big.detections().resize(129);
  EXPECT_FALSE(dds::FillPlainFrame(big, slot.get(), &why));
}

// `mnemo echo mnemo/camera/frames_lent` and recordings decode a lent frame with the schema:
// char arrays as their text, pixels as sizes.
TEST(Idl, SchemaDecoderReadsALentFrame) {
  auto slot = std::make_unique<PlainFrame>();
  std::string why;
  ASSERT_TRUE(dds::FillPlainFrame(SmallFrame(), slot.get(), &why)) << why;
  const auto j = DecodeGenerated<PlainFramePubSubType>(*slot, "mnemo::msg::PlainFrame");
  EXPECT_EQ(j["robot_id"], std::string(64, 'r'));
  EXPECT_EQ(j["episode_id"], "ep-3");
  EXPECT_EQ(j["seq"], 41);
  EXPECT_EQ(j["color_bytes"], 24);
  EXPECT_EQ(j["color"]["size"], 921600);
  EXPECT_EQ(j["detections"][0]["label"], "mug");
  EXPECT_EQ(j["detections"][1]["mask_value"], 2);
  EXPECT_EQ(j["detections"].size(), 128u);
}

TEST(Idl, EveryTopicTypeHasItsIdlAndARawTypeOfTheSameShape) {
  for (const auto& t : dds::topics::kAll) {
    EXPECT_NE(idl::BuiltinSchema().FindStruct(t.type), nullptr) << t.type;
    EXPECT_FALSE(idl::BuiltinSchemaText(t.type).empty()) << t.type;
    auto generated = dds::GeneratedType(t.type);
    auto raw = dds::RawPubSubType::Create(t.type);
    ASSERT_TRUE(generated && raw) << t.type;
    EXPECT_STREQ(raw->getName(), generated->getName());
    EXPECT_EQ(raw->m_isGetKeyDefined, generated->m_isGetKeyDefined) << t.type;
    EXPECT_EQ(raw->is_bounded(), generated->is_bounded()) << t.type;
  }
  EXPECT_EQ(dds::RawPubSubType::Create("mnemo::msg::NoSuchType"), nullptr);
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
