#include "stack.h"

#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <CLI/CLI.hpp>

#include "core/paths.h"
#include "core/shutdown.h"
#include "dds/convert.h"
#include "dds/topics.h"
#include "dds/world_msg.h"
#include "mnemo/records/episode.pb.h"
#include "world/home.h"

namespace mnemo::tools {
namespace {

using namespace std::chrono_literals;

void Mix(uint64_t* h, const std::string& s) {
  for (unsigned char c : s) {
    *h ^= c;
    *h *= 1099511628211ull;
  }
  *h ^= 0xff;  // field separator
  *h *= 1099511628211ull;
}

}  // namespace

bool ParseServiceSettings(const std::vector<std::string>& configs, const std::vector<std::string>& sets, StackOptions* so,
                          std::string* error) {
  static const char* kServices[] = {"camera_source", "memory", "planner", "feedback", "trainer", "detector"};
  auto known = [](const std::string& s) { return std::find(std::begin(kServices), std::end(kServices), s) != std::end(kServices); };
  for (const auto& c : configs) {
    const size_t eq = c.find('=');
    if (eq == std::string::npos || !known(c.substr(0, eq))) {
      *error = "--config '" + c + "': takes SERVICE=FILE, SERVICE one of camera_source, memory, planner, feedback, trainer, detector";
      return false;
    }
    if (!std::ifstream(c.substr(eq + 1))) {
      *error = "--config '" + c + "': cannot open " + c.substr(eq + 1);
      return false;
    }
    so->service_configs[c.substr(0, eq)] = c.substr(eq + 1);
  }
  for (const auto& s : sets) {
    const size_t dot = s.find('.'), eq = s.find('=');
    if (dot == std::string::npos || eq == std::string::npos || eq < dot || !known(s.substr(0, dot))) {
      *error = "--set '" + s + "': takes SERVICE.field=value, SERVICE one of camera_source, memory, planner, feedback, trainer, detector";
      return false;
    }
    so->service_overrides.push_back(s);
  }
  return true;
}

void AddServiceSettings(CLI::App* cmd, std::vector<std::string>* configs, std::vector<std::string>* sets) {
  cmd->add_option("--config", *configs,
                  "a service's config file, SERVICE=FILE (protobuf text format; deploy/config/ has examples), repeatable");
  cmd->add_option("--set", *sets,
                  "a service's config field, SERVICE.field=value, e.g. planner.likelihood=llm (after --config), repeatable");
}

std::unique_ptr<Subprocess> Stack::Launch(const std::string& name, const std::vector<std::string>& args,
                                          std::string* error) {
  Subprocess::Options o;
  o.argv = {paths::ServiceExecutable(name), "--domain", std::to_string(domain_), "--log-level",
            options_.log_level};
  o.argv.insert(o.argv.end(), args.begin(), args.end());
  if (!options_.participant_profile.empty()) {
    o.argv.insert(o.argv.end(), {"--set", "service.dds.participant_profile=" + options_.participant_profile});
  }
  if (options_.statistics) o.argv.insert(o.argv.end(), {"--set", "service.dds.statistics=true"});
  auto config = options_.service_configs.find(name);
  if (config != options_.service_configs.end()) o.argv.insert(o.argv.end(), {"-c", config->second});
  for (const auto& set : options_.service_overrides) {
    if (set.compare(0, name.size() + 1, name + ".") == 0) o.argv.insert(o.argv.end(), {"--set", set.substr(name.size() + 1)});
  }
  o.env = options_.env;
  if (options_.echo_services) o.echo_prefix = "[" + name + "] ";
  auto p = Subprocess::Start(o, error);
  if (!p) {
    *error = name + " did not start: " + *error;
    return nullptr;
  }
  if (!p->WaitForLine("mnemo-ready", 30s)) {
    // Its own words say why (a bad option, a config error): they belong in our message.
    const auto lines = p->Lines();
    std::string tail;
    for (size_t k = lines.size() > 5 ? lines.size() - 5 : 0; k < lines.size(); ++k) tail += "\n  " + lines[k];
    const auto rc = p->Wait(2s);
    *error = name + " did not become ready" + (rc ? " (exit status " + std::to_string(*rc) + ")" : "") +
             (tail.empty() ? std::string(": it printed nothing") : ":" + tail);
    return nullptr;
  }
  return p;
}

bool Stack::StartService(const std::string& name, std::vector<std::string> args, std::string* error) {
  auto p = Launch(name, args, error);
  if (!p) return false;
  std::lock_guard<std::mutex> lock(services_mutex_);
  services_.push_back({name, std::move(args), std::move(p), 0});
  return true;
}

void Stack::Supervise() {
  // A service that dies is started again with its own arguments after a backoff that doubles per
  // restart (0.5 s to 8 s), and given up after kMaxRestarts: a crash loop must not spin. The
  // episode in flight may fail (its process's state is gone); the run goes on with the next.
  constexpr int kMaxRestarts = 5;
  std::unique_lock<std::mutex> lock(services_mutex_);
  while (!stopping_) {
    supervisor_cv_.wait_for(lock, 250ms, [&] { return stopping_; });
    for (size_t i = 0; i < services_.size() && !stopping_; ++i) {
      auto& svc = services_[i];
      if (!svc.proc) continue;
      const auto rc = svc.proc->Wait(0ms);
      if (!rc) continue;
      if (ShutdownRequested()) break;  // Ctrl-C reached the services too: they are meant to stop
      if (svc.restarts >= kMaxRestarts) {
        std::fprintf(stderr, "mnemo stack: %s exited (status %d) after %d restarts; not restarting it again\n",
                     svc.name.c_str(), *rc, svc.restarts);
        svc.proc.reset();
        continue;
      }
      const auto backoff = std::chrono::milliseconds(500 << std::min(svc.restarts, 4));
      std::fprintf(stderr, "mnemo stack: %s exited (status %d); restarting it in %.1f s (restart %d of at most %d)\n",
                   svc.name.c_str(), *rc, backoff.count() / 1000.0, svc.restarts + 1, kMaxRestarts);
      ++svc.restarts;
      if (supervisor_cv_.wait_for(lock, backoff, [&] { return stopping_; })) break;
      const std::string name = svc.name;
      const std::vector<std::string> args = svc.args;
      lock.unlock();  // a start takes seconds; the run reads services_ meanwhile
      std::string error;
      auto p = Launch(name, args, &error);
      lock.lock();
      if (!p) {
        std::fprintf(stderr, "mnemo stack: restarting %s failed: %s\n", name.c_str(), error.c_str());
        continue;  // tried again on the next pass, with the next backoff
      }
      std::fprintf(stderr, "mnemo stack: restarted %s (pid %d)\n", name.c_str(), static_cast<int>(p->pid()));
      services_[i].proc = std::move(p);
    }
  }
  lock.unlock();
  StopServices();
}


void PrintStepLine(const StepLine& l) {
  std::fprintf(stderr, "  step %-3u %-64s %s%s\n", l.index, l.program.c_str(), l.success ? "ok" : "FAILED: ",
               l.success ? "" : l.failure_reason.c_str());
}

bool Stack::StartDiscoveryServer(std::string* error) {
  const std::string& listen = options_.discovery_server_listen;
  const size_t colon = listen.rfind(':');
  if (colon == std::string::npos) {
    *error = "discovery server address '" + listen + "' is not ip:port";
    return false;
  }
  Subprocess::Options o;
  o.argv = {"/usr/bin/env", "fastdds", "discovery", "-i", "0", "-l", listen.substr(0, colon), "-p", listen.substr(colon + 1)};
  if (options_.echo_services) o.echo_prefix = "[discovery] ";
  discovery_server_ = Subprocess::Start(o, error);
  if (!discovery_server_) return false;
  if (!discovery_server_->WaitForLine("Server Addresses", 30s)) {
    std::string tail;
    for (const auto& l : discovery_server_->Lines()) tail += "\n  " + l;
    *error = "the discovery server on " + listen + " did not start:" + tail;
    return false;
  }
  return true;
}

bool CountsAsRollout(const EpisodeResult& r, std::string* why_not) {
  if (!r.superseded_by.empty()) {
    *why_not = "the trainer gave it up before its verdict and handed it out again as " + r.superseded_by;
    return false;
  }
  records::EpisodeRecord stored;
  if (r.stored && stored.ParseFromArray(r.stored->record().data(), static_cast<int>(r.stored->record().size())) &&
      !stored.complete()) {
    *why_not = "it was stored incomplete (" + stored.incomplete_reason() + ")";
    return false;
  }
  return true;
}

std::vector<std::string> Stack::TrainerArgs() const {
  std::vector<std::string> args = {"--set", "round_episodes=" + std::to_string(options_.round_episodes)};
  if (options_.trainer_assigns) {
    // The pool's homes drawn by `sampling`, under this run's episode ids; nothing goes out before
    // the camera_source, the feedback collector and the CLI all listen.
    char temperature[32];
    std::snprintf(temperature, sizeof temperature, "%.17g", options_.temperature);
    for (const std::string& kv : {"episodes.first_seed=" + std::to_string(options_.first_seed),
                                  "episodes.last_seed=" + std::to_string(options_.last_seed),
                                  "episodes.sampling=" + options_.sampling, "episodes.temperature=" + std::string(temperature),
                                  "episodes.max_rollouts=" + std::to_string(options_.max_rollouts),
                                  "episodes.rng_seed=" + std::to_string(options_.rng_seed), "episodes.run_id=" + run_id_,
                                  std::string("episodes.wait_for_readers=3"),
                                  "episodes.episode_timeout_s=" + std::to_string(std::chrono::duration<double>(options_.episode_timeout).count())}) {
      args.insert(args.end(), {"--set", kv});
    }
    // A trainer the supervisor restarts resumes this run (trainer_store.h); the file lives as long
    // as the run, and records stored while it was down are looked up in the collector's database.
    if (!TrainerStatePath().empty()) {
      args.insert(args.end(), {"--set", "state_db=" + TrainerStatePath(), "--set", "feedback_database=" + options_.feedback_db});
    }
  }
  return args;
}

std::string Stack::TrainerStatePath() const {
  if (options_.feedback_db.empty() || options_.attach) return "";
  return options_.feedback_db + ".trainer-" + run_id_;
}

bool Stack::StartServices(std::string* error) {
  if (!options_.discovery_server_listen.empty() && !StartDiscoveryServer(error)) return false;
  if (!options_.launch.empty()) {
    for (const auto& p : options_.launch) {
      if (!StartService(p.service, p.args, error)) return false;
    }
    return true;
  }
  // The feedback collector first, so it hears every episode from its first event.
  if (!options_.feedback_db.empty() && !StartService("feedback", {"--set", "database=" + options_.feedback_db}, error)) {
    return false;
  }
  // The memory first: the camera's very first frame then already has its consumer (back-pressure
  // holds it until the memory has the map), so not even that one is lost.
  if (!StartService("memory", {}, error) ||
      !StartService("camera_source", {"--set", "robot_id=" + options_.robot_id, "--set", "sim.detector=" + options_.detector,
                                         "--set", "sim.person_rate=" + std::to_string(options_.person_rate),
                                         "--set", std::string("publish_compressed=") + (options_.compressed ? "true" : "false")},
                       error)) {
    return false;
  }
  // A trainer that hands out episodes starts last, from Start(), once the CLI listens.
  if (options_.planner && options_.learn && !options_.trainer_assigns && !StartService("trainer", TrainerArgs(), error)) {
    return false;
  }
  if (options_.planner) {
    std::vector<std::string> args = {"--set", "strategy=" + options_.strategy};
    if (options_.learn) {
      args.insert(args.end(), {"--set", "likelihood=learned"});  // from the trainer's policy updates
    } else if (!options_.likelihood_file.empty()) {
      args.insert(args.end(), {"--set", "likelihood=learned", "--set", "likelihood_file=" + options_.likelihood_file});
    }
    if (!StartService("planner", args, error)) return false;
  }
  return true;
}

std::unique_ptr<Stack> Stack::Start(const StackOptions& options, std::string* error) {
  std::unique_ptr<Stack> s(new Stack());
  s->options_ = options;
  s->domain_ = options.domain;
  if (s->domain_ < 0) {
    s->lease_ = DomainLease::Acquire(error);
    if (!s->lease_) return nullptr;
    s->domain_ = s->lease_->domain_id();
  }
  s->run_id_ = "r" + std::to_string(std::chrono::duration_cast<std::chrono::seconds>(
                                         std::chrono::system_clock::now().time_since_epoch()).count()) +
               "-" + std::to_string(getpid());
  if (!options.attach && !s->StartServices(error)) return nullptr;
  if (!options.launch.empty()) {
    // A host's share of a deployment: supervise it; the CLI's readers would wait for services
    // that run on other hosts.
    s->supervisor_ = std::thread([self = s.get()] { self->Supervise(); });
    return s;
  }
  dds::ParticipantOptions po;
  po.domain_id = s->domain_;
  po.name = "mnemo/cli";
  // The driver hands out episodes and tasks, the trainer's job, so with security on it takes the
  // trainer's identity (the only one allowed to publish them).
  po.security_identity = dds::ToolSecurityIdentity("trainer");
  if (!options.participant_profile.empty()) po.profile = options.participant_profile;
  s->participant_ = dds::Participant::Create(po, error);
  if (!s->participant_) return nullptr;
  auto& p = *s->participant_;
  Stack* self = s.get();
  const std::string robot = options.robot_id;
  // How long the CLI waits for the services to match it. DDS-Security authenticates each pair of
  // participants first (a handshake Fast DDS re-sends at doubling intervals from 0.5 s); on this
  // 2-core machine, with other secured stacks starting alongside, that passed 20 s (1 run in 8).
  const auto match_wait = p.options().security_keystore.empty() ? std::chrono::seconds(20) : std::chrono::seconds(60);
  const std::string match_wait_str = std::to_string(match_wait.count()) + " s";
  // Every callback keeps only this robot's samples of the current episode, or of one the trainer
  // already handed out that the CLI will follow next.
  auto find = [self, robot](const auto& m) { return self->Find(m.robot_id(), m.episode_id()); };
  using namespace dds::topics;
  s->maps_ = dds::Reader<msg::StaticMapPubSubType>::Create(p, kStaticMap, [=](const auto& m) {
    std::lock_guard<std::mutex> lock(self->mutex_);
    if (auto* e = find(m)) e->map = m;
    self->cv_.notify_all();
  }, error);
  s->truth_ = dds::Reader<msg::GroundTruthPubSubType>::Create(p, kGroundTruth, [=](const auto& m) {
    std::lock_guard<std::mutex> lock(self->mutex_);
    if (auto* e = find(m)) {
      e->truth = m;
      const Eigen::Vector2d xy(m.true_world_T_base().position().x(), m.true_world_T_base().position().y());
      // Bounded: a point per 5 cm moved, at most 20000 (1 km) per episode.
      auto& path = e->path;
      if ((path.empty() || (path.back() - xy).norm() >= 0.05) && path.size() < 20000) path.push_back(xy);
    }
    self->cv_.notify_all();
  }, error);
  s->memory_ = dds::Reader<msg::MemoryStatePubSubType>::Create(p, kMemoryState, [=](const auto& m) {
    std::lock_guard<std::mutex> lock(self->mutex_);
    if (auto* e = find(m)) e->memory = m;
    self->cv_.notify_all();
  }, error);
  s->updates_ = dds::Reader<msg::MemoryUpdatePubSubType>::Create(p, kMemoryUpdates, [=](const msg::MemoryUpdate& u) {
    std::lock_guard<std::mutex> lock(self->mutex_);
    auto* e = find(u);
    if (!e) return;
    ++e->updates;
    for (const auto& op : u.ops()) {
      Mix(&e->hash, std::to_string(static_cast<int>(op.kind())) + " " + std::to_string(op.entity_id()) + " " + op.description());
    }
  }, error);
  s->action_reader_ = dds::Reader<msg::ActionPubSubType>::CreateWithMeta(p, kActions, [=](const msg::Action& a,
                                                                                         const dds::SampleMeta& meta) {
    std::lock_guard<std::mutex> lock(self->mutex_);
    auto* e = find(a);
    if (e && e->programs.size() < 10000) {
      e->programs[a.action_id()] = a.program();
      e->policy_version = std::max(e->policy_version, a.policy_version());
      if (e->action_writers.size() < 16) e->action_writers.insert(meta.writer);
    }
  }, error);
  s->results_ = dds::Reader<msg::ActionResultPubSubType>::Create(p, kActionResults, [=](const msg::ActionResult& r) {
    std::lock_guard<std::mutex> lock(self->mutex_);
    auto* e = find(r);
    if (!e || e->results.size() >= 10000) return;
    if (!e->results.count(r.action_id())) e->result_order.push_back(r.action_id());
    e->results[r.action_id()] = r;
    self->cv_.notify_all();
  }, error);
  s->step_feedback_ = dds::Reader<msg::StepFeedbackPubSubType>::Create(p, kStepFeedback, [=](const msg::StepFeedback& f) {
    std::lock_guard<std::mutex> lock(self->mutex_);
    auto* e = find(f);
    if (e && e->target_reached.size() < 10000) e->target_reached[f.action_id()] = f.target_reached();
    self->cv_.notify_all();
  }, error);
  s->task_feedback_ = dds::Reader<msg::TaskFeedbackPubSubType>::Create(p, kTaskFeedback, [=](const auto& f) {
    std::lock_guard<std::mutex> lock(self->mutex_);
    if (auto* e = find(f)) e->outcome = f;
    self->cv_.notify_all();
  }, error);
  s->status_ = dds::Reader<msg::TaskStatusPubSubType>::Create(p, kTaskStatus, [=](const auto& st) {
    std::lock_guard<std::mutex> lock(self->mutex_);
    if (auto* e = find(st)) e->status = st;
    self->cv_.notify_all();
  }, error);
  s->health_reader_ = dds::Reader<msg::HealthPubSubType>::Create(p, kHealth, [=](const msg::Health& h) {
    std::lock_guard<std::mutex> lock(self->mutex_);
    self->health_[h.service()] = h;  // the newest of each service
    self->health_by_instance_[{h.service(), h.instance()}] = h;
    self->cv_.notify_all();
  }, error);
  if (!options.feedback_db.empty()) {
    s->records_ = dds::Reader<msg::EpisodeRecordPubSubType>::Create(p, kEpisodeRecords, [=](const msg::EpisodeRecord& r) {
      std::lock_guard<std::mutex> lock(self->mutex_);
      if (auto* e = self->Find(r.robot_id(), r.episode_id())) e->stored = r;
      self->cv_.notify_all();
    }, error);
    if (!s->records_) return nullptr;
  }
  if (options.learn) {
    s->policy_ = dds::Reader<msg::PolicyUpdatePubSubType>::Create(p, kPolicy, [=](const msg::PolicyUpdate& u) {
      std::lock_guard<std::mutex> lock(self->mutex_);
      if (u.model() == "likelihood" && (!self->latest_policy_ || u.version() > self->latest_policy_->version())) {
        self->latest_policy_ = u;
      }
      self->cv_.notify_all();
    }, error);
    if (!s->policy_) return nullptr;
  }
  if (!options.trainer_assigns) {
    s->assignments_ = dds::Writer<msg::EpisodeAssignmentPubSubType>::Create(p, kAssignments, error);
    s->tasks_ = dds::Writer<msg::TaskPubSubType>::Create(p, kTasks, error);
    if (!s->assignments_ || !s->tasks_) return nullptr;
  }
  // Only a tour without a planner needs the CLI to act (with security on, only the planner's
  // identity may publish actions, so a tour is then refused here with that reason).
  if (!options.planner) s->actions_ = dds::Writer<msg::ActionPubSubType>::Create(p, kActions, error);
  if (!s->maps_ || !s->truth_ || !s->memory_ || !s->updates_ || !s->action_reader_ || !s->results_ || !s->step_feedback_ ||
      !s->task_feedback_ || !s->status_ || !s->health_reader_ || (!options.planner && !s->actions_)) {
    return nullptr;
  }
  // Commands go out only once their readers matched: a sample written before that is lost.
  size_t feedback = options.feedback_db.empty() ? 0 : 1;
  if (options.attach && feedback == 0 && s->tasks_) {
    // Attached (`mnemo task` beside `mnemo up`), the CLI runs no collector but one may be on the
    // domain: it must match the task writer too, or a short episode is over, and its task
    // disposed, before the collector's late match (stored "no task"). Health is state: each
    // service's latest arrives as its writer matches. The collector is discovered with the
    // planner and the camera but its health may come after theirs, so it gets a moment more
    // (kCollectorGrace, an event wait: a domain with no collector pays it once per CLI).
    constexpr auto kCollectorGrace = std::chrono::seconds(1);
    const size_t needed = options.planner ? 2 : 1;
    if (s->tasks_->WaitForMatched(needed, match_wait) &&
        s->WaitUntil(match_wait, [&] { return s->health_.count("camera_source") && (!options.planner || s->health_.count("planner")); })) {
      feedback = s->WaitUntil(kCollectorGrace, [&] { return s->health_.count("feedback") > 0; }) ? 1 : 0;
    }
  }
  const size_t task_readers = (options.planner ? 2 : 1) + feedback;  // the planner, camera_source (the judge), feedback
  if ((s->assignments_ && !s->assignments_->WaitForMatched(1 + feedback, match_wait)) ||
      (s->actions_ && !s->actions_->WaitForMatched(2 + feedback, match_wait)) ||  // camera_source, memory (and feedback)
      (s->tasks_ && !s->tasks_->WaitForMatched(task_readers, match_wait))) {
    *error = "the services did not match the CLI's writers within " + match_wait_str;
    return nullptr;
  }
  // ...and the CLI hears everything an episode says from its first sample on.
  std::vector<std::pair<const char*, dds::ReaderBase*>> readers = {
      {"static map", s->maps_.get()}, {"ground truth", s->truth_.get()}, {"memory state", s->memory_.get()},
      {"memory updates", s->updates_.get()}, {"action results", s->results_.get()},
      {"step feedback", s->step_feedback_.get()}, {"task feedback", s->task_feedback_.get()}};
  if (s->records_) readers.push_back({"episode records", s->records_.get()});
  if (options.planner) {
    readers.push_back({"actions", s->action_reader_.get()});
    readers.push_back({"task status", s->status_.get()});
  }
  for (const auto& [what, r] : readers) {
    if (!r->WaitForMatched(1, match_wait)) {
      *error = std::string("the CLI's ") + what + " reader matched no service within " + match_wait_str;
      return nullptr;
    }
  }
  if (options.trainer_assigns) {
    // The episodes start as soon as the trainer hands them out, so everything the CLI reports
    // must reach it from then on: its readers matched (above) and, for the one writer that says
    // so, the writer's side too (a volatile record written before it knew the CLI is not sent).
    if (!s->WaitUntil(match_wait, [&] {
          auto it = s->health_.find("feedback");
          if (it == s->health_.end()) return false;
          for (const auto& c : it->second.counters()) {
            if (c.name() == "record_readers") return c.value() >= 1 + options.other_record_readers;
          }
          return false;
        })) {
      *error = "the feedback service's record writer did not match the CLI within " + match_wait_str;
      return nullptr;
    }
    // The trainer hands out the episodes: the CLI follows its robot's, in the order they come.
    // Created last, once the CLI hears everything an episode says: a trainer that is already
    // running (bench scale's drivers attach to one) hands out as soon as this reader matches.
    s->assignment_reader_ = dds::Reader<msg::EpisodeAssignmentPubSubType>::Create(p, kAssignments,
        [=](const msg::EpisodeAssignment& a) {
          std::lock_guard<std::mutex> lock(self->mutex_);
          // A re-sent assignment (same id) or one of another robot is not a new episode.
          if (a.robot_id() != robot || a.episode_id().empty() || a.episode_id() == self->ep_.id ||
              self->early_.count(a.episode_id())) {
            return;
          }
          if (self->queued_.size() >= 16) {  // bounded: a CLI that stopped following keeps the newest
            self->early_.erase(self->queued_.front().episode_id());
            self->queued_.pop_front();
          }
          self->early_[a.episode_id()].id = a.episode_id();
          self->queued_.push_back(a);
          self->cv_.notify_all();
        }, error);
    if (!s->assignment_reader_) return nullptr;
    // Attached (bench scale's drivers), the trainer is the deployment's own.
    if (!options.attach && !s->StartService("trainer", s->TrainerArgs(), error)) return nullptr;
    if (!s->assignment_reader_->WaitForMatched(1, match_wait)) {
      *error = "the trainer's assignment writer did not match the CLI within " + match_wait_str;
      return nullptr;
    }
  }
  if (!s->health_reader_->WaitForMatched(s->services_.size(), match_wait)) {
    *error = "not every service's health writer matched within " + match_wait_str;
    return nullptr;
  }
  // From here on, it is the supervisor's to start a service that died: started from its thread,
  // which lives until Stop(), as Subprocess's PR_SET_PDEATHSIG needs.
  s->supervisor_ = std::thread([self] { self->Supervise(); });
  return s;
}

Stack::~Stack() { Stop(); }

int Stack::Stop() {
  {
    std::lock_guard<std::mutex> lock(services_mutex_);
    stopping_ = true;
  }
  supervisor_cv_.notify_all();
  assignments_.reset();
  tasks_.reset();
  assignment_reader_.reset();
  actions_.reset();
  // The supervisor stops the services itself (StopServices) before its thread ends: a service it
  // restarted is tied to that thread by PR_SET_PDEATHSIG and would otherwise get a SIGTERM
  // while being stopped.
  if (supervisor_.joinable()) {
    supervisor_.join();
  } else {
    StopServices();
  }
  if (discovery_server_) {
    discovery_server_->Signal(SIGINT);  // fastdds discovery stops on SIGINT
    if (!discovery_server_->Wait(10s)) discovery_server_->Stop();
    discovery_server_.reset();
  }
  if (options_.trainer_assigns && !TrainerStatePath().empty()) {
    for (const char* suffix : {"", "-wal", "-shm"}) unlink((TrainerStatePath() + suffix).c_str());
  }
  return stop_rc_;
}

std::vector<Stack::Usage> Stack::ServiceUsage() {
  std::vector<Usage> out;
  std::lock_guard<std::mutex> lock(services_mutex_);
  const double tick = static_cast<double>(sysconf(_SC_CLK_TCK));
  for (const auto& svc : services_) {
    if (!svc.proc) continue;
    Usage u;
    u.service = svc.name;
    u.pid = static_cast<int>(svc.proc->pid());
    // /proc/PID/stat: fields 14 and 15 are utime and stime in clock ticks; the command name (field
    // 2) is in parentheses and may hold spaces, so count from its closing one.
    std::ifstream stat("/proc/" + std::to_string(u.pid) + "/stat");
    std::string line;
    if (std::getline(stat, line)) {
      std::istringstream rest(line.substr(line.rfind(')') + 2));
      std::string field;
      double utime = 0, stime = 0;
      for (int k = 3; k <= 15 && rest >> field; ++k) {
        if (k == 14) utime = std::atof(field.c_str());
        if (k == 15) stime = std::atof(field.c_str());
      }
      u.cpu_s = (utime + stime) / tick;
    }
    std::ifstream status("/proc/" + std::to_string(u.pid) + "/status");
    while (std::getline(status, line)) {
      if (line.rfind("VmRSS:", 0) == 0) u.rss_mb = std::atof(line.c_str() + 6) / 1024.0;
      if (line.rfind("VmHWM:", 0) == 0) u.peak_rss_mb = std::atof(line.c_str() + 6) / 1024.0;
    }
    out.push_back(u);
  }
  return out;
}

void Stack::StopServices() {
  std::lock_guard<std::mutex> lock(services_mutex_);
  int rc = 0;
  // Reverse start order: the planner stops commanding before the robot goes away.
  for (auto it = services_.rbegin(); it != services_.rend(); ++it) {
    if (it->proc && it->proc->Stop() != 0) rc = 1;
    it->proc.reset();
  }
  services_.clear();
  stop_rc_ = rc;
}

std::vector<Eigen::Vector2d> Stack::Path() {
  std::lock_guard<std::mutex> lock(mutex_);
  return ep_.path;
}

void Stack::BeginEpisode(const std::string& episode_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = early_.find(episode_id);
  if (it != early_.end()) {
    ep_ = std::move(it->second);  // what it said before the CLI turned to it
    early_.erase(it);
  } else {
    ep_ = Episode{};
    ep_.id = episode_id;
  }
}

Stack::Episode* Stack::Find(const std::string& robot_id, const std::string& episode_id) {
  if (robot_id != options_.robot_id || episode_id.empty()) return nullptr;
  if (episode_id == ep_.id) return &ep_;
  auto it = early_.find(episode_id);
  return it == early_.end() ? nullptr : &it->second;
}

template <class P>
bool Stack::WaitUntil(std::chrono::milliseconds timeout, P pred) {
  std::unique_lock<std::mutex> lock(mutex_);
  return cv_.wait_for(lock, timeout, [&] { return pred() || ShutdownRequested(); }) && pred();
}

std::optional<msg::StaticMap> Stack::WaitForMap(std::chrono::milliseconds timeout) {
  if (!WaitUntil(timeout, [&] { return ep_.map.has_value(); })) return std::nullopt;
  std::lock_guard<std::mutex> lock(mutex_);
  return ep_.map;
}

std::optional<msg::ActionResult> Stack::WaitForResult(const std::string& action_id, std::chrono::milliseconds timeout) {
  if (!WaitUntil(timeout, [&] { return ep_.results.count(action_id) > 0; })) return std::nullopt;
  std::lock_guard<std::mutex> lock(mutex_);
  return ep_.results[action_id];
}

std::optional<msg::GroundTruth> Stack::WaitForGroundTruth(std::chrono::milliseconds timeout) {
  if (!WaitUntil(timeout, [&] { return ep_.truth.has_value(); })) return std::nullopt;
  std::lock_guard<std::mutex> lock(mutex_);
  return ep_.truth;
}

std::optional<msg::MemoryState> Stack::WaitForMemory(uint64_t min_frame_seq, std::chrono::milliseconds timeout) {
  if (!WaitUntil(timeout, [&] { return ep_.memory && ep_.memory->frame_seq() >= min_frame_seq; })) return std::nullopt;
  std::lock_guard<std::mutex> lock(mutex_);
  return ep_.memory;
}

EpisodeResult Stack::RunTask(uint64_t seed, const std::string& episode_id, const world::Task& task,
                             const std::function<void(const StepLine&)>& on_step) {
  EpisodeResult out;
  out.episode_id = episode_id;
  out.instruction = task.instruction;
  out.home_seed = seed;
  BeginEpisode(episode_id);
  const msg::Task t = dds::TaskToMsg(task, options_.robot_id, episode_id);
  msg::EpisodeAssignment a;
  a.robot_id(options_.robot_id);
  a.assignment_id(episode_id);
  a.episode_id(episode_id);
  a.home_seed(seed);
  a.task(t);
  const auto t0 = std::chrono::steady_clock::now();
  assignments_->Write(a);
  tasks_->Write(t);
  Follow(t0, on_step, &out);
  tasks_->Dispose(t);  // no longer the robot's current task: a planner started later must not take it up
  Collect(t0, &out);
  return out;
}

std::optional<EpisodeResult> Stack::FollowNext(std::chrono::milliseconds wait,
                                               const std::function<void(const StepLine&)>& on_step,
                                               const std::function<void(uint64_t, const std::string&)>& on_begin) {
  if (!WaitUntil(wait, [&] { return !queued_.empty(); })) return std::nullopt;
  msg::EpisodeAssignment a;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    a = queued_.front();
    queued_.pop_front();
  }
  EpisodeResult out;
  out.episode_id = a.episode_id();
  out.retry_of = a.retry_of();
  out.assigned_policy_version = a.task().min_policy_version();
  out.instruction = a.task().instruction();
  out.home_seed = a.home_seed();
  BeginEpisode(a.episode_id());
  if (on_begin) on_begin(out.home_seed, out.instruction);
  const auto t0 = std::chrono::steady_clock::now();
  Follow(t0, on_step, &out);
  Collect(t0, &out);
  return out;
}

void Stack::Follow(std::chrono::steady_clock::time_point t0, const std::function<void(const StepLine&)>& on_step,
                   EpisodeResult* out) {
  size_t reported = 0;
  std::optional<std::chrono::steady_clock::time_point> next_seen;  // when a next episode was handed out
  const auto deadline = t0 + options_.episode_timeout;
  while (!ShutdownRequested()) {
    std::vector<StepLine> fresh;
    bool done = false, superseded = false;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait_for(lock, 200ms, [&] {
        return ep_.outcome.has_value() || ep_.result_order.size() > reported || (!queued_.empty() && !next_seen);
      });
      for (; reported < ep_.result_order.size(); ++reported) {
        const auto& id = ep_.result_order[reported];
        const auto& r = ep_.results[id];
        StepLine line;
        line.index = static_cast<uint32_t>(reported);
        line.action_id = id;
        line.program = ep_.programs.count(id) ? ep_.programs[id] : "(program of " + id + " not seen)";
        line.success = r.success();
        line.failure_reason = r.failure_reason();
        line.target_reached = ep_.target_reached.count(id) ? ep_.target_reached[id] : r.success();
        fresh.push_back(line);
      }
      done = ep_.outcome.has_value();
      // The trainer handed this robot another episode before this one's verdict: it gave this one
      // up (its worker was lost) and hands it out again under a new id. The verdict and the next
      // assignment come from different writers, so the verdict gets a few seconds to catch up.
      if (!done && !queued_.empty()) {
        if (!next_seen) next_seen = std::chrono::steady_clock::now();
        if (std::chrono::steady_clock::now() - *next_seen > 3s) {
          superseded = true;
          out->superseded_by = queued_.front().episode_id();
        }
      }
    }
    for (const auto& l : fresh) {
      out->steps.push_back(l);
      if (on_step) on_step(l);
    }
    if (done) break;
    if (superseded) {
      out->error = out->episode_id + " was given up by the trainer and handed out again as " + out->superseded_by;
      return;
    }
    if (std::chrono::steady_clock::now() > deadline) {
      char limit[32];
      std::snprintf(limit, sizeof(limit), "%g", std::chrono::duration<double>(options_.episode_timeout).count());
      out->error = out->episode_id + " did not finish in " + limit + " s";
      break;
    }
  }
  // The planner's last status follows its Done step; give it a moment to arrive.
  WaitUntil(1s, [&] { return ep_.status && (ep_.status->state() == msg::TASK_SUCCEEDED || ep_.status->state() == msg::TASK_FAILED); });
}

void Stack::Collect(std::chrono::steady_clock::time_point t0, EpisodeResult* out) {
  // The feedback service stores the episode once its last step value is in.
  if (records_ && ep_.outcome.has_value()) WaitUntil(10s, [&] { return ep_.stored.has_value(); });
  // The judge's step values come on their own topic, in either order with the results, so a line
  // may have gone out with the result's success standing in. Counting failed steps from those
  // would depend on arrival order: the episode's lines take the judge's values once they are in.
  if (ep_.outcome.has_value()) {
    WaitUntil(2s, [&] {
      for (const auto& l : out->steps) {
        if (!ep_.target_reached.count(l.action_id)) return false;
      }
      return true;
    });
  }
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto& l : out->steps) {
    auto it = ep_.target_reached.find(l.action_id);
    if (it != ep_.target_reached.end()) l.target_reached = it->second;
  }
  out->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (ep_.outcome) {
    out->finished = true;
    out->outcome = *ep_.outcome;
  } else if (out->error.empty()) {
    out->error = "stopped";
  }
  if (ep_.status) out->planner_belief = ep_.status->message();
  out->memory_updates = ep_.updates;
  out->op_stream_hash = ep_.hash;
  out->final_truth = ep_.truth;
  out->final_memory = ep_.memory;
  out->path = ep_.path;
  out->stored = ep_.stored;
  out->policy_version = ep_.policy_version;
  out->action_writers = ep_.action_writers.size();
}

std::optional<msg::PolicyUpdate> Stack::WaitForPolicy(uint32_t min_version, std::chrono::milliseconds timeout) {
  if (!WaitUntil(timeout, [&] { return latest_policy_ && latest_policy_->version() >= min_version; })) return std::nullopt;
  std::lock_guard<std::mutex> lock(mutex_);
  return latest_policy_;
}

nlohmann::json Stack::ServiceCounters(std::chrono::milliseconds wait) {
  const auto now = dds::NowTime();
  // Health goes out once a second: wait for a sample of each process stamped after `now` (a
  // process that died sends none: the wait ends at `wait` and its last sample counts).
  std::vector<std::string> names;
  {
    std::lock_guard<std::mutex> lock(services_mutex_);
    for (const auto& svc : services_) names.push_back(svc.name);
  }
  auto fresh = [&](const msg::Health& h) {
    return h.stamp().sec() > now.sec() || (h.stamp().sec() == now.sec() && h.stamp().nanosec() >= now.nanosec());
  };
  WaitUntil(wait, [&] {
    for (const auto& name : names) {
      if (!health_.count(name)) return false;
    }
    for (const auto& [key, h] : health_by_instance_) {
      if (!fresh(h)) return false;
    }
    return true;
  });
  std::lock_guard<std::mutex> lock(mutex_);
  // Each service's counters summed over its processes (rollout workers run several).
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [key, h] : health_by_instance_) {
    nlohmann::json& c = out[key.first];
    if (c.is_null()) c = nlohmann::json::object();
    for (const auto& kv : h.counters()) c[kv.name()] = c.value(kv.name(), int64_t{0}) + kv.value();
  }
  return out;
}

/// What the services counted about frames and waits over the whole run: the figures that say
/// whether anything was lost or waited out.
nlohmann::json PipelineFigures(Stack& stack) {
  const auto c = stack.ServiceCounters();
  auto get = [&](const char* service, const char* counter) -> int64_t {
    return c.contains(service) && c[service].contains(counter) ? c[service][counter].get<int64_t>() : 0;
  };
  // Every "rejected/<topic>/<field>" counter of a service for one topic, summed.
  auto rejected = [&](const char* service, const std::string& topic) -> int64_t {
    int64_t n = 0;
    if (!c.contains(service)) return n;
    for (const auto& [name, v] : c[service].items()) {
      if (name.rfind("rejected/" + topic + "/", 0) == 0) n += v.get<int64_t>();
    }
    return n;
  };
  return {{"frames_published", get("camera_source", "frames")},
          {"frames_published_without_reader", get("camera_source", "frames_without_reader")},
          {"frames_consumed_by_memory", get("memory", "frames")},
          {"frames_lost", get("memory", "frames_lost")},
          {"frames_dropped", get("memory", "frames_dropped")},
          {"frames_before_map", get("memory", "frames_before_map")},
          {"frames_rejected", rejected("memory", "mnemo/camera/frames")},
          {"memory_ack_timeouts", get("camera_source", "memory_ack_timeouts")},
          {"planner_memory_wait_timeouts", get("planner", "memory_wait_timeouts")},
          {"planner_stale_policy_starts", get("planner", "stale_policy_starts")},
          {"inputs_rejected", {{"camera_source", get("camera_source", "inputs_rejected")},
                               {"memory", get("memory", "inputs_rejected")},
                               {"planner", get("planner", "inputs_rejected")}}}};
}

}  // namespace mnemo::tools
