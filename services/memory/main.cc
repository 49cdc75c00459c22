// memory: the Embodied Perception Memory service.
//   memory --config deploy/config/memory.pbtxt [--domain 5] [--set state_dir=/var/lib/mnemo]
#include "memory_config.h"
#include "memory_node.h"
#include "memory_topics.h"
#include "service/service_main.h"

int main(int argc, char** argv) {
  return mnemo::RunServiceMain<mnemo::config::MemoryConfig, mnemo::memory::MemoryNode>(
      argc, argv, "memory", "mnemo memory: frames in, EPM ops and entity lists out", mnemo::memory::ValidateConfig,
      mnemo::memory::Endpoints());
}
