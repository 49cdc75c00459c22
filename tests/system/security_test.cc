// DDS-Security with the builtin plugins, end to end: a keystore made by tools/make-keystore, the
// stack started with `mnemo --security DIR up` (each service with its own identity), a task given
// with `mnemo --security DIR task`, and three peers in this process that try what an intruder
// would: one without credentials, one with a certificate of another CA, and a monitor whose
// credentials are valid but whose permissions let it read only.
#include <gtest/gtest.h>

#include <condition_variable>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/inbox.h"
#include "dds/endpoint.h"
#include "dds/health_publisher.h"
#include "dds/participant.h"
#include "dds/raw_type.h"
#include "dds/topics.h"
#include "mnemo/msg/feedbackPubSubTypes.h"
#include "mnemo/msg/healthPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/sensorPubSubTypes.h"
#include "mnemo/msg/typesPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "camera_source_topics.h"
#include "detector_topics.h"
#include "feedback_topics.h"
#include "memory_topics.h"
#include "planner_topics.h"
#include "test_support.h"
#include "trainer_topics.h"

namespace mnemo {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;

const char* const kIdentities[] = {"camera_source", "memory", "planner", "feedback", "trainer", "detector", "monitor"};

// Which remote participants a peer authenticated and discovered, and when: printed when a wait
// fails, to tell a handshake that never finished from one that finished late.
class Trace : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    Add(std::string("discovery ") + std::to_string(static_cast<int>(info.status)) + " " +
        info.info.m_participantName.to_string() + " " + Guid(info.info.m_guid));
  }
  void onParticipantAuthentication(eprosima::fastdds::dds::DomainParticipant*,
                                   eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
    Add(std::string(info.status == info.AUTHORIZED_PARTICIPANT ? "authorized " : "unauthorized ") + Guid(info.guid));
  }
  std::string Text() {
    std::lock_guard<std::mutex> l(m_);
    return text_;
  }

 private:
  static std::string Guid(const eprosima::fastrtps::rtps::GUID_t& g) {
    std::ostringstream o;
    o << g.guidPrefix;
    return o.str();
  }
  void Add(const std::string& line) {
    std::lock_guard<std::mutex> l(m_);
    if (++times_[line] > 1) return;  // an impostor is refused again at each announcement: once is enough
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    text_ += "  " + std::to_string(t) + " s " + line + "\n";
  }
  std::mutex m_;
  std::string text_;
  std::map<std::string, int> times_;
  const std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

std::unique_ptr<dds::Participant> Peer(const std::string& keystore, const std::string& identity, std::string* error,
                                       Trace* trace = nullptr) {
  dds::ParticipantOptions o;
  o.listener = trace;
  if (keystore.empty()) {
    // A secured stack does not listen on multicast (dds::OneMetatrafficChannel): a stranger that
    // means harm sends to its unicast discovery ports, as a secured peer does.
    o.initial_peers = dds::LocalDiscoveryPeers(static_cast<uint32_t>(test::TestDomain()));
  }
  o.domain_id = test::TestDomain();
  o.name = "mnemo/test-" + (identity.empty() ? std::string("stranger") : identity);
  o.security_from_env = false;
  o.security_keystore = keystore;
  o.security_identity = identity;
  return dds::Participant::Create(o, error);
}

// Who the declared endpoints (dds/contract.h, the docs' topic table) let publish `spec`, as
// keystore identities: each service's own declaration ("monitor" publishes nothing). The trainer
// identity is also the CLI's driver when no trainer runs, which writes a subset of the trainer's.
bool TableLetsPublish(const dds::TopicSpec& spec, const std::string& identity) {
  for (const dds::Endpoints* e : {&camera_source::Endpoints(), &memory::Endpoints(), &planner::Endpoints(),
                                  &feedback::Endpoints(), &trainer::Endpoints(), &detector::Endpoints()}) {
    if (e->process == identity) return e->Writes(spec.name);
  }
  return false;
}

// Each identity may create a writer on exactly the topics the table gives it, and a reader on
// every topic but raw frames, which only the memory, the detector and monitors read. These are
// Fast DDS's local checks of the signed permissions; the remote side checks the same permissions
// when it matches.
TEST(Security, EachIdentityMayPublishExactlyWhatTheTopicTableGivesIt) {
  const std::string keystore = test::MakeKeystore("keystore");
  for (const std::string id : kIdentities) {
    std::string error;
    auto p = Peer(keystore, id, &error);
    ASSERT_TRUE(p) << id << ": " << error;
    for (const auto& spec : dds::topics::kAll) {
      // mnemo/types is written by each participant's type announcer with the generated type; a
      // raw endpoint cannot share it (the two writers below already announced theirs).
      if (spec.name == dds::topics::kTypes.name) continue;
      std::string werr;
      auto w = dds::RawWriter::Create(*p, spec, &werr);
      EXPECT_EQ(w != nullptr, TableLetsPublish(spec, id)) << id << " writer on " << spec.name << ": " << werr;
      if (!w) {
        EXPECT_NE(werr.find("may not publish"), std::string::npos) << werr;
      }
      std::string rerr;
      auto r = dds::RawReader::Create(*p, spec, [](const dds::RawSample&, const dds::RawMeta&) {}, &rerr);
      const bool may_read = !dds::IsRawFrames(spec.qos) || id == "memory" || id == "detector" || id == "monitor";
      EXPECT_EQ(r != nullptr, may_read) << id << " reader on " << spec.name << ": " << rerr;
    }
    std::string terr;
    auto types = dds::Writer<msg::TypeDescriptionPubSubType>::Create(*p, dds::topics::kTypes, &terr);
    EXPECT_EQ(types != nullptr, TableLetsPublish(dds::topics::kTypes, id)) << id << " on mnemo/types: " << terr;
  }
  // A missing file is named, not left to Fast DDS's log.
  std::string error;
  EXPECT_FALSE(Peer(keystore, "nobody", &error));
  EXPECT_NE(error.find("identities/nobody/cert.pem"), std::string::npos) << error;
}

// What one peer saw during the secured episode.
struct Seen {
  std::mutex m;
  std::condition_variable cv;
  int64_t frames = 0, health = 0, tasks = 0, results = 0;
  std::string episode;                 // the current task's episode, once a task was read
  std::set<std::string> result_ids;    // action ids the world answered
  std::set<std::string> services;      // whose health was heard: who this peer authenticated with
};

struct Watcher {
  Seen seen;
  std::vector<std::unique_ptr<dds::ReaderBase>> readers;
};

// Readers on frames, health, tasks and action results; false with `error` when one cannot be made.
bool Watch(dds::Participant& p, Watcher* w, std::string* error) {
  Seen* s = &w->seen;
  auto frames = dds::Reader<msg::FramePubSubType>::Create(p, dds::topics::kFrames, [s](const msg::Frame&) {
    std::lock_guard<std::mutex> l(s->m);
    ++s->frames;
  }, error);
  auto health = dds::Reader<msg::HealthPubSubType>::Create(p, dds::topics::kHealth, [s](const msg::Health& h) {
    std::lock_guard<std::mutex> l(s->m);
    ++s->health;
    s->services.insert(h.service());
    s->cv.notify_all();
  }, error);
  auto tasks = dds::Reader<msg::TaskPubSubType>::Create(p, dds::topics::kTasks, [s](const msg::Task& t) {
    std::lock_guard<std::mutex> l(s->m);
    ++s->tasks;
    s->episode = t.episode_id();
    s->cv.notify_all();
  }, error);
  auto results = dds::Reader<msg::ActionResultPubSubType>::Create(p, dds::topics::kActionResults,
                                                                 [s](const msg::ActionResult& r) {
    std::lock_guard<std::mutex> l(s->m);
    ++s->results;
    s->result_ids.insert(r.action_id());
  }, error);
  // The episode also shows in the robot's static map, from camera_source, a participant the
  // monitor authenticated with long before: the task comes from `mnemo task`, a participant that
  // lives for one episode, and the handshake with it sometimes finished only after the task was
  // disposed (2 runs in about 6 under load), so the test no longer hangs on that one handshake.
  auto maps = dds::Reader<msg::StaticMapPubSubType>::Create(p, dds::topics::kStaticMap, [s](const msg::StaticMap& m) {
    std::lock_guard<std::mutex> l(s->m);
    if (m.episode_id() == "episode_0") return;  // camera_source's idle start-up world
    s->episode = m.episode_id();
    s->cv.notify_all();
  }, error);
  if (!frames || !health || !tasks || !results || !maps) return false;
  w->readers.push_back(std::move(maps));
  w->readers.push_back(std::move(frames));
  w->readers.push_back(std::move(health));
  w->readers.push_back(std::move(tasks));
  w->readers.push_back(std::move(results));
  return true;
}

TEST(Security, TheSecuredStackCompletesATaskWhileStrangersNeitherReadNorAct) {
  const std::string keystore = test::MakeKeystore("keystore");
  const std::string foreign = test::MakeKeystore("foreign_keystore");  // another CA: valid-looking, not ours
  const std::string domain = std::to_string(test::TestDomain());
  auto up = test::Start({"mnemo", "--security", keystore, "up", "--domain", domain, "--db", "", "--log-level", "info"}, {{"MNEMO_FASTDDS_LOG", "warning"}});
  ASSERT_TRUE(up);
  const auto said = [](Subprocess& p) {
    std::string out;
    for (const auto& line : p.Lines()) out += line + "\n";
    return out;
  };
  ASSERT_TRUE(up->WaitForLine("mnemo-ready stack", 60s)) << said(*up);

  std::string error;
  Trace monitor_trace;
  auto monitor = Peer(keystore, "monitor", &error, &monitor_trace);
  ASSERT_TRUE(monitor) << error;
  auto stranger = Peer("", "", &error);  // no security plugins at all
  ASSERT_TRUE(stranger) << error;
  // Our services' names, signed by another CA: the memory's to read, the planner's to act.
  auto impostor = Peer(foreign, "memory", &error);
  ASSERT_TRUE(impostor) << error;
  auto impostor_planner = Peer(foreign, "planner", &error);
  ASSERT_TRUE(impostor_planner) << error;
  Watcher seen_by_monitor, seen_by_stranger, seen_by_impostor;
  ASSERT_TRUE(Watch(*monitor, &seen_by_monitor, &error)) << error;
  ASSERT_TRUE(Watch(*stranger, &seen_by_stranger, &error)) << error;
  ASSERT_TRUE(Watch(*impostor, &seen_by_impostor, &error)) << error;
  auto stranger_actions = dds::Writer<msg::ActionPubSubType>::Create(*stranger, dds::topics::kActions, &error);
  ASSERT_TRUE(stranger_actions) << error;
  auto impostor_actions = dds::Writer<msg::ActionPubSubType>::Create(*impostor_planner, dds::topics::kActions, &error);
  ASSERT_TRUE(impostor_actions) << error;  // its own (foreign) permissions allow it: only ours are refused

  // The monitor authenticated with each service: it hears their health. (All three: the episode id
  // below comes from camera_source's map, so that handshake must be done before the task.)
  const auto heard = [](Seen& s) {
    std::string out;
    for (const auto& name : s.services) out += name + " ";
    return out + "(" + std::to_string(s.health) + " health, " + std::to_string(s.frames) + " frames, " +
           std::to_string(s.tasks) + " tasks)";
  };
  {
    std::unique_lock<std::mutex> l(seen_by_monitor.seen.m);
    ASSERT_TRUE(seen_by_monitor.seen.cv.wait_for(l, 60s, [&] {
      for (const char* name : {"camera_source", "memory", "planner"})
        if (!seen_by_monitor.seen.services.count(name)) return false;
      return true;
    })) << "the monitor (" << monitor->raw()->guid() << ") heard " << heard(seen_by_monitor.seen) << "\n"
        << monitor_trace.Text() << "mnemo up said:\n" << said(*up);
  }
  // Valid credentials, no permission: none of the writers that command a robot can be made, so the
  // hardening's validation never even gets a sample to judge. (A second monitor participant: the
  // first reads some of these topics with their generated types, which a raw writer cannot share.)
  auto monitor_writer = Peer(keystore, "monitor", &error);
  ASSERT_TRUE(monitor_writer) << error;
  for (const auto* spec : {&dds::topics::kActions, &dds::topics::kTasks, &dds::topics::kAssignments,
                           &dds::topics::kPolicy, &dds::topics::kRobotState, &dds::topics::kMemoryState,
                           &dds::topics::kFrames}) {
    std::string werr;
    EXPECT_FALSE(dds::RawWriter::Create(*monitor_writer, *spec, &werr)) << spec->name;
    EXPECT_NE(werr.find("identity 'monitor' may not publish"), std::string::npos) << werr;
  }

  auto task = test::Start({"mnemo", "--security", keystore, "task", "Move the toilet paper to the counter top.", "--home",
                           "0", "--domain", domain, "--timeout", "150"});
  ASSERT_TRUE(task);
  // Once the task is out, the intruders send the step a planner would: with the real episode id
  // (read by the monitor, which may read), so only security stands between it and the robot.
  std::string episode;
  {
    std::unique_lock<std::mutex> l(seen_by_monitor.seen.m);
    ASSERT_TRUE(seen_by_monitor.seen.cv.wait_for(l, 60s, [&] { return !seen_by_monitor.seen.episode.empty(); }))
        << "no task seen; the monitor heard " << heard(seen_by_monitor.seen) << "; mnemo task said:\n" << said(*task);
    episode = seen_by_monitor.seen.episode;
  }
  for (int i = 0; i < 5; ++i) {
    msg::Action a;
    a.robot_id("robot_0");
    a.episode_id(episode);
    a.action_id("intruder-" + std::to_string(i));
    a.program("done()");
    EXPECT_TRUE(stranger_actions->Write(a));
    a.action_id("impostor-" + std::to_string(i));
    EXPECT_TRUE(impostor_actions->Write(a));
  }
  ASSERT_EQ(task->Wait(180s).value_or(-1), 0);
  std::string text;
  bool in = false;
  for (const auto& l : task->Lines()) {
    if (l == "{") in = true;
    if (in) text += l + "\n";
    if (l == "}") in = false;
  }
  const json verdict = json::parse(text);
  EXPECT_GT(verdict["sim_steps"].get<int>(), 0) << verdict.dump();  // the judge ran the planner's steps

  // The monitor saw the episode: frames (by data-sharing, in the robot's partition), health, the
  // task and the world's answers to the planner's steps, and none to the intruders'.
  {
    std::lock_guard<std::mutex> l(seen_by_monitor.seen.m);
    EXPECT_GT(seen_by_monitor.seen.frames, 0);
    EXPECT_GT(seen_by_monitor.seen.results, 0);
    for (const auto& id : seen_by_monitor.seen.result_ids) {
      EXPECT_EQ(id.rfind("intruder-", 0), std::string::npos) << id;
      EXPECT_EQ(id.rfind("impostor-", 0), std::string::npos) << id;
    }
  }
  // Neither intruder matched anyone or received anything.
  for (auto* w : {&seen_by_stranger, &seen_by_impostor}) {
    std::lock_guard<std::mutex> l(w->seen.m);
    EXPECT_EQ(w->seen.frames, 0);
    EXPECT_EQ(w->seen.health, 0);
    EXPECT_EQ(w->seen.tasks, 0);
    EXPECT_EQ(w->seen.results, 0);
  }
  EXPECT_EQ(stranger_actions->matched(), 0u);
  EXPECT_EQ(impostor_actions->matched(), 0u);
  for (const auto& r : seen_by_stranger.readers) EXPECT_EQ(r->matched(), 0u) << r->spec().name;
  for (const auto& r : seen_by_impostor.readers) EXPECT_EQ(r->matched(), 0u) << r->spec().name;
  up->Stop();
}

// Per-robot identities (tools/make-keystore --robot): robot_1's camera_source key, stolen, can
// speak for robot_1 only. Its writers live in robot_1's partition (its permissions allow no
// other, checked locally here and by every remote at matching), and the collector refuses its
// samples for robot_0 even when it speaks first for robot_0's episode, so it never becomes
// robot_0's judge. robot_0's own camera identity is then heard, and the episode is stored with
// its verdict and step values. The memory matches robot_0's raw-frame writer, in robot_0's frames
// partition on this host.
TEST(Security, ARobotsIdentityWritesOnlyItsOwnRobotsSamples) {
  const std::string keystore = test::MakeKeystore("keystore_robots", {"--robot", "robot_0", "--robot", "robot_1"});
  const std::string domain = std::to_string(test::TestDomain());
  const std::string db = test::TempDir("secured_feedback") + "/feedback.db";
  const std::vector<std::string> secured = {"--domain", domain, "--set", "service.dds.security_keystore=" + keystore,
                                            "--set", "service.health_period_s=0.2"};
  auto with = [&](std::vector<std::string> argv) {
    argv.insert(argv.end(), secured.begin(), secured.end());
    return argv;
  };
  auto feedback = test::StartReady(with({"feedback", "--set", "database=" + db}), 60s);
  auto memory = test::StartReady(with({"memory", "--set", "state_dir=" + test::TempDir("secured_memory")}), 60s);
  ASSERT_TRUE(feedback && memory);
  std::string error;
  auto judge = Peer(keystore, "camera_source.robot_0", &error);
  ASSERT_TRUE(judge) << error;
  auto thief = Peer(keystore, "camera_source.robot_1", &error);
  ASSERT_TRUE(thief) << error;
  auto commander = Peer(keystore, "trainer", &error);
  ASSERT_TRUE(commander) << error;
  auto planner = Peer(keystore, "planner", &error);
  ASSERT_TRUE(planner) << error;
  auto monitor = Peer(keystore, "monitor", &error);
  ASSERT_TRUE(monitor) << error;
  // A planner of robot_1's own (the per-worker layout), whose key was stolen too.
  auto planner_thief = Peer(keystore, "planner.robot_1", &error);
  ASSERT_TRUE(planner_thief) << error;
  EXPECT_EQ(judge->bound_robot(), "robot_0");
  EXPECT_EQ(thief->bound_robot(), "robot_1");
  EXPECT_EQ(planner->bound_robot(), "");
  EXPECT_EQ(planner_thief->bound_robot(), "robot_1");

  // The thief's permissions: no writer outside robot_1's partitions, not even in the default one.
  for (const std::string& partition : {std::string(), dds::RobotPartition("robot_0")}) {
    eprosima::fastdds::dds::PublisherQos pq = eprosima::fastdds::dds::PUBLISHER_QOS_DEFAULT;
    if (!partition.empty()) pq.partition().push_back(partition.c_str());
    auto* pub = thief->raw()->create_publisher(pq);
    ASSERT_NE(pub, nullptr);
    std::string terr;
    auto* topic = thief->GetTopic(dds::topics::kTaskFeedback,
                                  eprosima::fastdds::dds::TypeSupport(new msg::TaskFeedbackPubSubType()), &terr);
    ASSERT_NE(topic, nullptr) << terr;
    EXPECT_EQ(pub->create_datawriter(topic, eprosima::fastdds::dds::DATAWRITER_QOS_DEFAULT), nullptr)
        << "robot_1's identity made a verdict writer in partition '" << partition << "'";
  }

  Inbox<msg::Health> health;
  Inbox<msg::EpisodeRecord> stored;
  auto health_reader = dds::Reader<msg::HealthPubSubType>::Create(*monitor, dds::topics::kHealth,
                                                                 [&](const msg::Health& h) { health.Push(h); }, &error);
  auto records = dds::Reader<msg::EpisodeRecordPubSubType>::Create(
      *monitor, dds::topics::kEpisodeRecords, [&](const msg::EpisodeRecord& r) { stored.Push(r); }, &error);
  auto tasks = dds::Writer<msg::TaskPubSubType>::Create(*commander, dds::topics::kTasks, &error);
  auto actions = dds::Writer<msg::ActionPubSubType>::Create(*planner, dds::topics::kActions, &error);
  auto results = dds::Writer<msg::ActionResultPubSubType>::Create(*judge, dds::topics::kActionResults, &error);
  auto steps = dds::Writer<msg::StepFeedbackPubSubType>::Create(*judge, dds::topics::kStepFeedback, &error);
  auto verdicts = dds::Writer<msg::TaskFeedbackPubSubType>::Create(*judge, dds::topics::kTaskFeedback, &error);
  auto maps = dds::Writer<msg::StaticMapPubSubType>::Create(*judge, dds::topics::kStaticMap, &error);
  auto forged_verdicts = dds::Writer<msg::TaskFeedbackPubSubType>::Create(*thief, dds::topics::kTaskFeedback, &error);
  auto forged_steps = dds::Writer<msg::StepFeedbackPubSubType>::Create(*thief, dds::topics::kStepFeedback, &error);
  auto forged_maps = dds::Writer<msg::StaticMapPubSubType>::Create(*thief, dds::topics::kStaticMap, &error);
  auto forged_actions = dds::Writer<msg::ActionPubSubType>::Create(*planner_thief, dds::topics::kActions, &error);
  ASSERT_TRUE(health_reader && records && tasks && actions && results && steps && verdicts && maps && forged_verdicts &&
              forged_steps && forged_maps && forged_actions)
      << error;
  // The collector (and the memory, for maps) matched each: the thief's writers too, in robot_1's
  // partition, which its permissions allow.
  for (dds::WriterBase* w : std::initializer_list<dds::WriterBase*>{tasks.get(), actions.get(), results.get(), steps.get(),
                                                                    verdicts.get(), forged_verdicts.get(), forged_steps.get(),
                                                                    forged_actions.get()}) {
    ASSERT_TRUE(w->WaitForMatched(1, 60s)) << w->spec().name;
  }
  ASSERT_TRUE(maps->WaitForMatched(2, 60s) && forged_maps->WaitForMatched(2, 60s) && records->WaitForMatched(1, 60s));
  auto frames = dds::Writer<msg::FramePubSubType>::Create(*judge, dds::topics::kFrames, &error);
  ASSERT_TRUE(frames) << error;
  EXPECT_TRUE(frames->WaitForMatched(1, 60s)) << "the memory does not read frames in robot_0's partition";

  const std::string ep = "ep_secured";
  // The thief speaks first for robot_0's episode: its map, a step value and a failed verdict.
  msg::StaticMap forged_map;
  forged_map.robot_id("robot_0");
  forged_map.episode_id(ep);
  forged_map.grid().resolution_m(0.05);
  ASSERT_TRUE(forged_maps->Write(forged_map));
  msg::StepFeedback forged_step;
  forged_step.robot_id("robot_0");
  forged_step.episode_id(ep);
  forged_step.action_id("a0");
  forged_step.target_reached(false);
  ASSERT_TRUE(forged_steps->Write(forged_step));
  msg::TaskFeedback forged_verdict;
  forged_verdict.robot_id("robot_0");
  forged_verdict.episode_id(ep);
  forged_verdict.task_id(ep);
  forged_verdict.success(false);
  forged_verdict.sim_steps(999);
  ASSERT_TRUE(forged_verdicts->Write(forged_verdict));
  // And robot_1's planner commands robot_0 first: the step stored must be robot_0's planner's.
  // robot_0's one step of episode `ep`, as `skill`.
  auto step_of = [&](const char* program, msg::Skill skill) {
    msg::Action a;
    a.robot_id("robot_0");
    a.episode_id(ep);
    a.task_id(ep);
    a.action_id("a0");
    a.program(program);
    msg::SkillCall call;
    call.skill(skill);
    a.calls().push_back(call);
    return a;
  };
  ASSERT_TRUE(forged_actions->Write(step_of("wait()", msg::SKILL_WAIT)));
  for (auto* w : std::initializer_list<dds::WriterBase*>{forged_maps.get(), forged_steps.get(), forged_verdicts.get(),
                                                         forged_actions.get()}) {
    ASSERT_TRUE(w->WaitForAcknowledgments(20s)) << w->spec().name;
  }
  auto counted = [&](const std::string& service, const std::string& counter) {
    return health.WaitFor(
        [&](const msg::Health& h) { return h.service() == service && dds::CounterIn(h, counter) >= 1; }, 30s).has_value();
  };
  EXPECT_TRUE(counted("feedback", "foreign/mnemo/feedback/task")) << "robot_1's verdict for robot_0";
  EXPECT_TRUE(counted("feedback", "foreign/mnemo/feedback/step")) << "robot_1's step value for robot_0";
  EXPECT_TRUE(counted("memory", "foreign/mnemo/world/static_map")) << "robot_1's map for robot_0";
  EXPECT_TRUE(counted("feedback", "foreign/mnemo/planner/actions")) << "robot_1's planner's action for robot_0";

  // robot_0's episode, from its own identities.
  msg::StaticMap map;
  map.robot_id("robot_0");
  map.episode_id(ep);
  map.grid().resolution_m(0.05);
  ASSERT_TRUE(maps->Write(map));
  msg::Task t;
  t.robot_id("robot_0");
  t.episode_id(ep);
  t.task_id(ep);
  t.instruction("Put the mug on the table");
  msg::GoalPredicate g;
  g.predicate("on");
  g.subject("Mug");
  g.target("DiningTable");
  t.goals().push_back(g);
  ASSERT_TRUE(tasks->Write(t));
  ASSERT_TRUE(actions->Write(step_of("done()", msg::SKILL_DONE)));
  ASSERT_TRUE(actions->WaitForAcknowledgments(20s));
  msg::ActionResult r;
  r.robot_id("robot_0");
  r.episode_id(ep);
  r.action_id("a0");
  r.success(true);
  r.calls_executed(1);
  ASSERT_TRUE(results->Write(r));
  msg::StepFeedback step;
  step.robot_id("robot_0");
  step.episode_id(ep);
  step.action_id("a0");
  step.target_reached(true);
  ASSERT_TRUE(steps->Write(step));
  ASSERT_TRUE(steps->WaitForAcknowledgments(20s) && results->WaitForAcknowledgments(20s));
  msg::TaskFeedback verdict;
  verdict.robot_id("robot_0");
  verdict.episode_id(ep);
  verdict.task_id(ep);
  verdict.success(true);
  verdict.percent_complete(1.0);
  verdict.sim_steps(12);
  ASSERT_TRUE(verdicts->Write(verdict));

  const auto record = stored.WaitFor([&](const msg::EpisodeRecord& e) { return e.episode_id() == ep; }, 60s);
  ASSERT_TRUE(record) << "robot_0's episode was not stored: its judge was refused?";
  EXPECT_TRUE(record->outcome().success()) << "the stolen key's verdict was stored";
  EXPECT_EQ(record->outcome().sim_steps(), 12u);
  ASSERT_EQ(record->nodes().size(), 1u);
  EXPECT_TRUE(record->nodes()[0].step_value()) << "the stolen key's step value was stored";
  EXPECT_EQ(record->nodes()[0].action().program(), "done()") << "the stolen planner key's step was stored";
  const auto mem = health.WaitFor([](const msg::Health& h) { return h.service() == "memory"; }, 10s);
  ASSERT_TRUE(mem);
  EXPECT_GE(dds::CounterIn(*mem, "episodes"), 1) << "the memory did not take robot_0's own map";
  EXPECT_EQ(feedback->Stop(), 0);
  memory->Stop();
}

// A keystore's files are checked before Fast DDS sees them: a missing one is named, and a
// service refuses to start with it, saying so.
TEST(Security, AServiceWithoutItsCredentialsDoesNotStartAndSaysWhichFileIsMissing) {
  const std::string keystore = test::MakeKeystore("keystore");
  std::remove((keystore + "/identities/planner/permissions.p7s").c_str());
  auto p = test::Start({"planner", "--domain", std::to_string(test::TestDomain()), "--set",
                        "service.dds.security_keystore=" + keystore});
  ASSERT_TRUE(p);
  EXPECT_NE(p->Wait(30s).value_or(0), 0);
  std::string out;
  for (const auto& l : p->Lines()) out += l + "\n";
  EXPECT_NE(out.find("identities/planner/permissions.p7s"), std::string::npos) << out;
}

}  // namespace
}  // namespace mnemo
