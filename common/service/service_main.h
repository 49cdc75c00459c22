#pragma once
// The whole main() of a service: flags, config (exit 2 naming file, line and field on a bad
// one), runtime (held to the service's declared endpoints), node, run, clean shutdown. A
// service's main.cc is one call:
//   return mnemo::RunServiceMain<config::MemoryConfig, memory::MemoryNode>(argc, argv, "memory",
//                                                                         "...", memory::ValidateConfig,
//                                                                         memory::Endpoints());
#include <cstdio>
#include <string>

#include "core/heap.h"
#include "core/shutdown.h"
#include "core/version.h"
#include "service/cli_parse.h"
#include "service/service_runtime.h"

namespace mnemo {

template <class Config, class Node, class Validate>
int RunServiceMain(int argc, char** argv, const char* name, const char* description, Validate validate,
                   const dds::Endpoints& endpoints) {
  InstallShutdownHandler();  // first: every thread started later inherits the blocked signals
  // Before any thread makes an arena of its own; refused, frames only cost more page faults.
  if (!KeepFrameBuffersInHeap()) std::fprintf(stderr, "%s: the C library refused the heap thresholds (core/heap.h)\n", name);
  CLI::App app{description};
  app.set_version_flag("--version", std::string(name) + " " + VersionString());
  ServiceArgs args;
  AddServiceFlags(app, &args);
  int parse_rc = 0;
  if (!ParseCommandLine(app, argc, argv, &parse_rc)) return parse_rc;
  Config config;
  ConfigLoader loader;
  ConfigError error;
  if (!LoadServiceConfig(args, &config, &loader, &error) || !validate(config, loader, &error)) {
    std::fprintf(stderr, "%s: %s\n", name, error.ToString().c_str());
    return kExitConfigError;
  }
  std::string err;
  auto runtime = ServiceRuntime::Create(name, config.service(), endpoints, &err);
  if (!runtime) {
    std::fprintf(stderr, "%s: %s\n", name, err.c_str());
    return kExitFailure;
  }
  int rc = kExitFailure;
  {
    auto node = Node::Create(config, *runtime, &err);  // destroyed before the runtime
    if (!node) {
      runtime->log().critical("{}", err);
      return kExitFailure;
    }
    rc = node->Run();
  }
  runtime->log().info("stopped");
  return rc;
}

}  // namespace mnemo
