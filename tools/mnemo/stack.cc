// The stack's life: Start() brings up the services (stack_args.cc, stack_supervise.cc), then the
// CLI's participant, what it observes of an episode (stack_observe.cc) and what it commands
// (stack_drive.cc), and waits until every side has matched; Stop() (stack_supervise.cc) ends it.
#include "stack.h"

#include <algorithm>

#include <unistd.h>

#include <chrono>

namespace mnemo::tools {

using namespace std::chrono_literals;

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
  if (!s->OpenParticipant(error) || !s->Observe(error) || !s->CreateCommandWriters(error) ||
      !s->WaitForCommandReaders(error) || !s->WaitForObservedWriters(error) ||
      (options.trainer_assigns && !s->FollowTrainer(error))) {
    return nullptr;
  }
  if (!s->health_reader_->WaitForMatched(s->services_.size(), s->match_wait_)) {
    *error = "not every service's health writer matched within " + s->MatchWaitText();
    return nullptr;
  }
  const bool runs_memory = std::any_of(s->services_.begin(), s->services_.end(), [](const Service& v) { return v.name == "memory"; });
  if (options.planner && runs_memory) {
    // The planner plans an episode's first step once the memory's state says it has the first
    // view. Its memory reader matching the memory's writer is discovery between two services,
    // which no CLI writer waits for: a first task sent before it (ROS 2 mode, 2 runs in 10) waited
    // out memory_wait_s. The planner's health counts the states it heard; the start-up view's
    // comes once that match is in. Bounded: a run goes on without it, as before.
    s->WaitUntil(s->match_wait_, [&] {
      auto it = s->health_.find("planner");
      if (it == s->health_.end()) return false;
      for (const auto& c : it->second.counters()) {
        if (c.name() == "memory_states") return c.value() >= 1;
      }
      return false;
    });
  }
  // From here on, it is the supervisor's to start a service that died: started from its thread,
  // which lives until Stop(), as Subprocess's PR_SET_PDEATHSIG needs.
  s->supervisor_ = std::thread([self = s.get()] { self->Supervise(); });
  return s;
}

bool Stack::OpenParticipant(std::string* error) {
  dds::ParticipantOptions po;
  po.domain_id = domain_;
  po.name = "mnemo/cli";
  // The driver hands out episodes and tasks, the trainer's job, so with security on it takes the
  // trainer's identity (the only one allowed to publish them).
  po.security_identity = dds::ToolSecurityIdentity("trainer");
  if (!options_.participant_profile.empty()) po.profile = options_.participant_profile;
  participant_ = dds::Participant::Create(po, error);
  if (!participant_) return false;
  // How long the CLI waits for the services to match it. DDS-Security authenticates each pair of
  // participants first (a handshake Fast DDS re-sends at doubling intervals from 0.5 s); on this
  // 2-core machine, with other secured stacks starting alongside, that passed 20 s (1 run in 8).
  match_wait_ = participant_->options().security_keystore.empty() ? std::chrono::seconds(20) : std::chrono::seconds(60);
  return true;
}

Stack::~Stack() { Stop(); }

}  // namespace mnemo::tools
