#include "commands.h"

#include <iostream>
#include <map>
#include <mutex>

#include <nlohmann/json.hpp>

#include "core/shutdown.h"
#include "dds/convert.h"
#include "dds/endpoint.h"
#include "dds/topics.h"
#include "dds_tools.h"
#include "mnemo/msg/healthPubSubTypes.h"

namespace mnemo::tools {
namespace {

const char* StateName(msg::ServiceState s) {
  switch (s) {
    case msg::SERVICE_STARTING: return "starting";
    case msg::SERVICE_RUNNING: return "running";
    case msg::SERVICE_DEGRADED: return "degraded";
    case msg::SERVICE_STOPPING: return "stopping";
  }
  return "?";
}

int EchoHealth(int domain, double seconds, int count, const std::string& profile) {
  std::string error;
  dds::ParticipantOptions po;
  po.domain_id = domain;
  po.profile = profile;
  po.name = "mnemo/cli";
  po.observer = true;
  auto participant = dds::Participant::Create(po, &error);
  if (!participant) {
    std::cerr << "mnemo health: " << error << "\n";
    return 1;
  }
  std::mutex m;
  int printed = 0;
  auto reader = dds::Reader<msg::HealthPubSubType>::Create(
      *participant, dds::topics::kHealth,
      [&](const msg::Health& h) {
        nlohmann::json counters = nlohmann::json::object();
        for (const auto& c : h.counters()) counters[c.name()] = c.value();
        nlohmann::json j = {{"service", h.service()}, {"instance", h.instance()}, {"state", StateName(h.state())},
                            {"version", h.version()}, {"stamp", dds::ToSeconds(h.stamp())},
                            {"uptime_s", h.uptime_s()}, {"counters", counters}, {"last_error", h.last_error()}};
        std::lock_guard<std::mutex> lock(m);
        std::cout << j.dump() << std::endl;
        if (++printed >= count && count > 0) RequestShutdown();
      },
      &error);
  if (!reader) {
    std::cerr << "mnemo health: " << error << "\n";
    return 1;
  }
  WaitForShutdown(std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000)));
  reader.reset();
  return (count > 0 && printed < count) ? 1 : 0;
}

}  // namespace

void AddHealthCommand(CLI::App& app, int* exit_code) {
  struct HealthOpts {
    int domain = 0;
    double seconds = 5.0;
    int count = 0;
    std::string profile = "mnemo.participant.local";
  };
  auto h = std::make_shared<HealthOpts>();
  auto* health = app.add_subcommand("health", "print every service's health samples as JSON lines");
  health->add_option("--domain", h->domain, "DDS domain id")->capture_default_str();
  AddRos2Flag(*health);
  health->add_option("--seconds", h->seconds, "listen this long")->capture_default_str();
  health->add_option("--count", h->count, "stop after this many samples (exit 1 if fewer came)");
  health->add_option("--participant-profile", h->profile)->capture_default_str();
  health->callback([h, exit_code] { *exit_code = EchoHealth(h->domain, h->seconds, h->count, h->profile); });
}

}  // namespace mnemo::tools
