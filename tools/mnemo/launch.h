#pragma once
// Launch descriptions (deploy/launch/*.pbtxt, mnemo.config.LaunchDescription): which service runs
// on which host with which config and DDS profile, and where the discovery server is. `mnemo up
// --launch FILE --host NAME` turns the processes of one host into a Stack that supervises them.
#include <string>

#include <nlohmann/json.hpp>

#include "stack.h"

namespace mnemo::tools {

struct LaunchRequest {
  std::string path;
  std::string host;              ///< empty: every process of the file, on this machine
  int domain = -1;               ///< >= 0 overrides the file's domain_id
  std::string discovery_server;  ///< overrides the file's discovery_server ("ip:port")
  std::string initial_peers;     ///< overrides the file's initial_peers ("ip[:port],...")
};

/// Reads and checks the description and fills `so` with this host's processes. False with
/// `error` naming the file, line and field (an unknown service, a missing config file, a host the
/// file does not name).
bool LoadLaunch(const LaunchRequest& request, StackOptions* so, std::string* error);

/// What LoadLaunch planned, for `mnemo up --launch ... --dry-run`.
nlohmann::json DescribeLaunch(const LaunchRequest& request, const StackOptions& so);

}  // namespace mnemo::tools
