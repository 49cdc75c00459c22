// trainer: fits models from the robot's own rollouts and publishes them as policy versions.
//   trainer --config deploy/config/trainer.pbtxt [--domain 5] [--set round_episodes=8]
#include "trainer_topics.h"
#include "service/service_main.h"
#include "trainer_config.h"
#include "trainer_node.h"

int main(int argc, char** argv) {
  return mnemo::RunServiceMain<mnemo::config::TrainerConfig, mnemo::trainer::TrainerNode>(
      argc, argv, "trainer", "mnemo trainer: models learned from rollouts, published as policy versions",
      mnemo::trainer::ValidateConfig,
      mnemo::trainer::Endpoints());
}
