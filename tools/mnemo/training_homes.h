#pragma once
// Likelihoods learned from a separate set of generated homes, as if every receptacle there had
// been searched once and its contents revealed. Used by the search and task benchmarks (the
// trainer fits the same model from rollouts).
#include <cstddef>
#include <cstdint>

#include "planning/likelihood.h"
#include "planning/receptacle_map.h"
#include "world/home.h"

namespace mnemo::tools {

planning::LearnedLikelihood TrainFromHomes(uint64_t first, uint64_t last, size_t* observations);
/// The planner's receptacle map of a home: from its static map only (grid, furniture).
planning::ReceptacleMap ReceptacleMapOf(const world::Home& home);

}  // namespace mnemo::tools
