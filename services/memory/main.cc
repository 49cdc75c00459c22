// memory: the Embodied Perception Memory service.
//   memory --config deploy/config/memory.pbtxt [--domain 5] [--set state_dir=/var/lib/mnemo]
#include <cstdio>

#include "core/shutdown.h"
#include "memory_node.h"

int main(int argc, char** argv) {
  mnemo::InstallShutdownHandler();
  CLI::App app{"mnemo memory: frames in, EPM ops and entity lists out"};
  mnemo::ServiceArgs args;
  mnemo::AddServiceFlags(app, &args);
  CLI11_PARSE(app, argc, argv);
  mnemo::config::MemoryConfig config;
  mnemo::ConfigLoader loader;
  mnemo::ConfigError error;
  if (!mnemo::LoadServiceConfig(args, &config, &loader, &error) || !mnemo::memory::ValidateConfig(config, loader, &error)) {
    std::fprintf(stderr, "memory: %s\n", error.ToString().c_str());
    return mnemo::kExitConfigError;
  }
  std::string err;
  auto runtime = mnemo::ServiceRuntime::Create("memory", config.service(), &err);
  if (!runtime) {
    std::fprintf(stderr, "memory: %s\n", err.c_str());
    return mnemo::kExitFailure;
  }
  int rc = mnemo::kExitFailure;
  {
    auto node = mnemo::memory::MemoryNode::Create(config, *runtime, &err);
    if (!node) {
      runtime->log().critical("{}", err);
      return mnemo::kExitFailure;
    }
    rc = node->Run();
  }
  runtime->log().info("stopped");
  return rc;
}
