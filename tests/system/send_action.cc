// Test helper: a short-lived peer that writes one Action and exits, as a script or a CLI would.
// Usage: send_action DOMAIN ROBOT ACTION_ID. It waits for a reader to match, writes, waits for
// the acknowledgment (at most 5 s) and exits 0; 1 when it could not.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "dds/endpoint.h"
#include "dds/topics.h"
#include "mnemo/msg/planningPubSubTypes.h"

int main(int argc, char** argv) {
  using namespace std::chrono_literals;
  if (argc != 4) {
    std::fprintf(stderr, "usage: send_action DOMAIN ROBOT ACTION_ID\n");
    return 2;
  }
  mnemo::dds::ParticipantOptions po;
  po.domain_id = std::atoi(argv[1]);
  po.name = "mnemo/send_action";
  std::string error;
  auto p = mnemo::dds::Participant::Create(po, &error);
  if (!p) return 1;
  auto w = mnemo::dds::Writer<mnemo::msg::ActionPubSubType>::Create(*p, mnemo::dds::topics::kActions, &error);
  if (!w || !w->WaitForMatched(1, 10s)) return 1;
  mnemo::msg::Action a;
  a.robot_id(argv[2]);
  a.action_id(argv[3]);
  mnemo::msg::SkillCall c;
  c.skill(mnemo::msg::SKILL_WAIT);
  a.calls().push_back(c);
  if (!w->Write(a)) return 1;
  return w->WaitForAcknowledgments(5s) ? 0 : 1;
}
