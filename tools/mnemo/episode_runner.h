#pragma once
// One episode with perception in the loop, in-process (no DDS): the simulated robot renders
// frames, the memory's geometric proposer turns them into ops, the planner reads the memory and
// emits steps, the world executes and judges them. The same cores the services run.
#include <string>

#include "geometric_proposer.h"
#include "sim_source.h"
#include "task_planner.h"

namespace mnemo::tools {

struct EpisodeOutcome {
  bool success = false;
  double percent_complete = 0;
  uint32_t sim_steps = 0, planning_cycles = 0, rearrangements = 0, extraneous = 0;
  double travel_m = 0;
  std::string reason;
  std::vector<double> decision_ms;
};

struct EpisodeSpec {
  uint64_t home_seed = 0;
  world::Task task;
  bool faulty_detector = true;
  double person_rate = 0;
  planner::PlannerOptions planner;
};

/// Hands one simulated frame to the memory's proposer, as the memory service does with a Frame.
bool FeedFrame(const camera_source::SimFrame& frame, memory::Memory* memory, memory::GeometricProposer* proposer,
               memory::FrameReport* report, std::string* error);

/// The memory's M^0 for a generated home: its furniture, as the static map describes it.
std::vector<memory::Furniture> StaticFurniture(const world::Home& home);

/// `likelihood` is borrowed.
EpisodeOutcome RunEpisode(const EpisodeSpec& spec, const planning::LikelihoodProvider& likelihood);

}  // namespace mnemo::tools
