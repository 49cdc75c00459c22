#include "launch.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <set>

#include "core/config.h"
#include "dds/participant.h"
#include "mnemo/config/launch.pb.h"

namespace mnemo::tools {
namespace {

constexpr const char* kServices[] = {"camera_source", "memory", "planner", "feedback", "trainer", "detector"};

std::string DirOf(const std::string& path) {
  const size_t slash = path.rfind('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

}  // namespace

bool LoadLaunch(const LaunchRequest& request, StackOptions* so, std::string* error) {
  config::LaunchDescription d;
  ConfigLoader loader;
  ConfigError ce;
  if (!loader.Load(request.path, {}, &d, &ce)) {
    *error = ce.ToString();
    return false;
  }
  auto fail = [&](const std::string& field, const std::string& why) {
    *error = loader.ErrorAt(d, field, why).ToString();
    return false;
  };
  if (d.domain_id() < 0 || d.domain_id() > 232) return fail("domain_id", "must be in [0, 232]");
  if (d.process_size() == 0) return fail("process", "no process to launch");
  std::set<std::string> hosts;
  for (int i = 0; i < d.process_size(); ++i) {
    const auto& p = d.process(i);
    const std::string at = "process[" + std::to_string(i) + "]";
    if (std::find(std::begin(kServices), std::end(kServices), p.service()) == std::end(kServices)) {
      return fail(at + ".service", "'" + p.service() + "' is not camera_source, memory, planner, feedback, trainer or detector");
    }
    if (p.host().empty()) return fail(at + ".host", "is required");
    if (!p.config().empty()) {
      const std::string cfg = p.config()[0] == '/' ? p.config() : DirOf(request.path) + "/" + p.config();
      if (!std::ifstream(cfg)) return fail(at + ".config", "cannot open " + cfg);
    }
    for (const auto& s : p.set()) {
      if (s.find('=') == std::string::npos) return fail(at + ".set", "'" + s + "' is not field.path=value");
    }
    hosts.insert(p.host());
  }
  const std::string server = request.discovery_server.empty() ? d.discovery_server() : request.discovery_server;
  if (!server.empty() && server.rfind(':') == std::string::npos) return fail("discovery_server", "'" + server + "' is not ip:port");
  if (!d.discovery_server_host().empty() && d.discovery_server().empty() && request.discovery_server.empty()) {
    return fail("discovery_server_host", "is set but discovery_server is not");
  }
  if (!request.host.empty() && !hosts.count(request.host) && request.host != d.discovery_server_host()) {
    std::string names;
    for (const auto& h : hosts) names += (names.empty() ? "" : ", ") + h;
    *error = request.path + ": no process runs on host '" + request.host + "' (hosts: " + names + ")";
    return false;
  }
  so->domain = request.domain >= 0 ? request.domain : d.domain_id();
  so->participant_profile = d.participant_profile();
  so->launch.clear();
  for (const auto& p : d.process()) {
    if (!request.host.empty() && p.host() != request.host) continue;
    StackOptions::Process proc{p.service(), {}};
    if (!p.config().empty()) proc.args = {"-c", p.config()[0] == '/' ? p.config() : DirOf(request.path) + "/" + p.config()};
    for (const auto& s : p.set()) proc.args.insert(proc.args.end(), {"--set", s});
    so->launch.push_back(std::move(proc));
  }
  if (!server.empty()) {
    so->env.push_back({"ROS_DISCOVERY_SERVER", server});
    if (request.host.empty() || request.host == d.discovery_server_host()) so->discovery_server_listen = server;
  }
  const std::string peers = request.initial_peers.empty() ? d.initial_peers() : request.initial_peers;
  if (!peers.empty()) {
    if (!server.empty()) return fail("initial_peers", "and discovery_server exclude each other: choose one discovery");
    std::vector<std::pair<std::string, uint16_t>> list;
    std::string why;
    if (!dds::ParseInitialPeers(peers, &list, &why)) return fail("initial_peers", why);
    so->env.push_back({"MNEMO_INITIAL_PEERS", peers});
  }
  if (so->launch.empty() && so->discovery_server_listen.empty()) {
    *error = request.path + ": nothing to start on host '" + request.host + "'";
    return false;
  }
  return true;
}

nlohmann::json DescribeLaunch(const LaunchRequest& request, const StackOptions& so) {
  nlohmann::json processes = nlohmann::json::array();
  for (const auto& p : so.launch) processes.push_back({{"service", p.service}, {"args", p.args}});
  std::string server, peers;
  for (const auto& [k, v] : so.env) {
    if (k == "ROS_DISCOVERY_SERVER") server = v;
    if (k == "MNEMO_INITIAL_PEERS") peers = v;
  }
  return {{"launch", request.path},
          {"host", request.host.empty() ? nlohmann::json("(every host)") : nlohmann::json(request.host)},
          {"domain", so.domain},
          {"participant_profile", so.participant_profile},
          {"discovery_server", server.empty() ? nlohmann::json(nullptr) : nlohmann::json(server)},
          {"runs_discovery_server", !so.discovery_server_listen.empty()},
          {"initial_peers", peers.empty() ? nlohmann::json(nullptr) : nlohmann::json(peers)},
          {"security_keystore", std::getenv("MNEMO_SECURITY_KEYSTORE") ? nlohmann::json(std::getenv("MNEMO_SECURITY_KEYSTORE"))
                                                                      : nlohmann::json(nullptr)},
          {"processes", processes}};
}

}  // namespace mnemo::tools
