#include "feedback_node.h"

#include <chrono>

#include "core/shutdown.h"
#include "dds/skills.h"
#include "core/stall_watch.h"
#include "dds/topics.h"
#include "feedback_msg.h"

namespace mnemo::feedback {

FeedbackNode::~FeedbackNode() {
  memory_.reset();
  maps_.reset();
  task_feedback_.reset();
  step_feedback_.reset();
  results_.reset();
  actions_.reset();
  assignments_.reset();
  tasks_.reset();
}

std::unique_ptr<FeedbackNode> FeedbackNode::Create(const config::FeedbackConfig& config, ServiceRuntime& runtime,
                                                   std::string* error) {
  std::unique_ptr<FeedbackNode> n(new FeedbackNode(config, runtime));
  if (!n->Subscribe(error)) return nullptr;
  return n;
}

bool FeedbackNode::Subscribe(std::string* error) {
  using namespace dds::topics;
  auto& p = rt_.participant();
  records_ = dds::Writer<msg::EpisodeRecordPubSubType>::Create(p, kEpisodeRecords, error);
  if (!records_) return false;
  service_ = FeedbackService::Create(config_, rt_.context(), *this, error);
  if (!service_) return false;
  FeedbackService& s = *service_;
  // The journal topics' writers keep their recent events for this reader (QosClass::kJournal): a
  // collector that comes back reads them again, and what it stored already is counted and dropped.
  // A robot's map, results and verdicts come from one process (the camera_source that judges it),
  // its actions from one planner, its memory states from one memory and its tasks and
  // assignments from one commander (From): another writer on the domain (a second stack, a
  // `mnemo play`) is refused and counted, so it cannot become a stored verdict, step value or
  // instruction.
  const auto replay = p.JournalReplayQos();
  tasks_ = rt_.SubscribeWithMeta<msg::TaskPubSubType>(kTasks, [this, &s](const msg::Task& t, const dds::SampleMeta& meta) {
    if (!From(commanders_, kTasks, t.robot_id(), meta.writer, "commander")) return;
    std::vector<records::GoalRecord> goals;
    for (const auto& g : t.goals()) goals.push_back(ToRecord(g));
    s.On("task", t.robot_id(), t.episode_id(), [&](Collector& c, double now, std::string* why) {
      return c.OnTask(now, t.robot_id(), t.episode_id(), t.task_id(), t.instruction(), goals, why);
    });
  }, error);
  assignments_ = rt_.SubscribeWithMeta<msg::EpisodeAssignmentPubSubType>(kAssignments, [this, &s](const msg::EpisodeAssignment& a,
                                                                                                 const dds::SampleMeta& meta) {
    if (!From(commanders_, kAssignments, a.robot_id(), meta.writer, "commander")) return;
    s.On("assignment", a.robot_id(), a.episode_id(), [&](Collector& c, double now, std::string* why) {
      return c.OnAssignment(now, a.robot_id(), a.episode_id(), a.home_seed(), why);
    });
  }, error, &replay);
  actions_ = rt_.SubscribeWithMeta<msg::ActionPubSubType>(kActions, [this, &s](const msg::Action& a, const dds::SampleMeta& meta) {
    if (!From(planners_, kActions, a.robot_id(), meta.writer, "planner")) return;
    const records::StepRecord step = ToRecord(a);
    s.On("action", a.robot_id(), a.episode_id(), [&](Collector& c, double now, std::string* why) {
      return c.OnAction(now, a.robot_id(), a.episode_id(), a.step_index(), step, why);
    });
  }, error, &replay);
  results_ = rt_.SubscribeWithMeta<msg::ActionResultPubSubType>(kActionResults, [this, &s](const msg::ActionResult& r, const dds::SampleMeta& meta) {
    if (!From(judges_, kActionResults, r.robot_id(), meta.writer, "camera_source")) return;
    s.On("result", r.robot_id(), r.episode_id(), [&](Collector& c, double now, std::string* why) {
      return c.OnResult(now, r.robot_id(), r.episode_id(), r.action_id(), r.success(), r.calls_executed(), r.failure_reason(),
                        r.travel_m(), r.sim_steps(), dds::FromMsg(r.cause()), r.seen_instead(), why);
    });
  }, error, &replay);
  step_feedback_ = rt_.SubscribeWithMeta<msg::StepFeedbackPubSubType>(kStepFeedback, [this, &s](const msg::StepFeedback& f, const dds::SampleMeta& meta) {
    if (!From(judges_, kStepFeedback, f.robot_id(), meta.writer, "camera_source")) return;
    s.On("step feedback", f.robot_id(), f.episode_id(), [&](Collector& c, double now, std::string* why) {
      return c.OnStepFeedback(now, f.robot_id(), f.episode_id(), f.action_id(), f.target_reached(), f.reason(), why);
    });
  }, error, &replay);
  task_feedback_ = rt_.SubscribeWithMeta<msg::TaskFeedbackPubSubType>(kTaskFeedback, [this, &s](const msg::TaskFeedback& f, const dds::SampleMeta& meta) {
    if (!From(judges_, kTaskFeedback, f.robot_id(), meta.writer, "camera_source")) return;
    const records::OutcomeRecord o = ToRecord(f);
    s.On("task feedback", f.robot_id(), f.episode_id(), [&](Collector& c, double now, std::string* why) {
      return c.OnTaskFeedback(now, f.robot_id(), f.episode_id(), o, why);
    });
  }, error, &replay);
  maps_ = rt_.SubscribeWithMeta<msg::StaticMapPubSubType>(kStaticMap, [this, &s](const msg::StaticMap& m, const dds::SampleMeta& meta) {
    if (!From(judges_, kStaticMap, m.robot_id(), meta.writer, "camera_source")) return;
    const std::vector<records::FurnitureRecord> furniture = FurnitureOf(m);
    s.On("static map", m.robot_id(), m.episode_id(), [&](Collector& c, double now, std::string* why) {
      return c.OnStaticMap(now, m.robot_id(), m.episode_id(), furniture, why);
    });
  }, error);
  memory_ = rt_.SubscribeWithMeta<msg::MemoryStatePubSubType>(kMemoryState, [this, &s](const msg::MemoryState& m, const dds::SampleMeta& meta) {
    if (!From(memories_, kMemoryState, m.robot_id(), meta.writer, "memory")) return;
    if (!s.FirstMemoryAfter(m.robot_id(), m.last_action_id())) return;
    const std::vector<records::Sighting> seen = SightingsOf(m);
    s.On("memory state", m.robot_id(), m.episode_id(), [&](Collector& c, double now, std::string* why) {
      return c.OnMemoryAfter(now, m.robot_id(), m.episode_id(), m.last_action_id(), seen, why);
    });
  }, error);
  return tasks_ && assignments_ && actions_ && results_ && step_feedback_ && task_feedback_ && maps_ && memory_;
}

bool FeedbackNode::From(ServiceRuntime::ProcessOwnership& owners, const dds::TopicSpec& topic, const std::string& robot,
                        const std::string& writer, const char* role) {
  return rt_.FromOwner(owners, topic.name, robot, writer, std::string("the ") + role + " of " + robot);
}

int FeedbackNode::Run() {
  rt_.AnnounceReady();
  // Stop.AFeedbackCollector... lost the episode judged during a stop past the lease: the
  // collector heard nothing after it resumed.
  const StallWatch stall(rt_.participant().LeaseDurationS(), rt_.context());
  while (!WaitForShutdown(std::chrono::milliseconds(200))) {
    service_->Tick();
    // Readers this writer knows (its side of the match): a launcher waits on it before any
    // episode starts, since a volatile record written before then never reaches that reader.
    rt_.counters().Get("record_readers") = static_cast<int64_t>(records_->matched());
  }
  service_->Tick();
  if (const size_t left = service_->unstored(); left > 0) {
    // Never silently: what the store refused to the end, and where its events still are.
    rt_.log().error("stopping with {} finished episodes not stored ({}): their events are in the journal where it "
                    "had room; the next start resumes those", left, service_->path());
    return kExitFailure;
  }
  return stall.stalled() ? kExitFailure : kExitOk;  // non-zero: a launcher (mnemo, systemd's on-failure) restarts it
}

}  // namespace mnemo::feedback
