#pragma once
// Likelihoods learned from a separate set of generated homes, as if every receptacle there had
// been searched once and its contents revealed. Used by the search and task benchmarks (the
// trainer fits the same model from rollouts).
#include <cstddef>
#include <cstdint>
#include <string>

#include "planning/likelihood.h"
#include "planning/receptacle_map.h"
#include "world/home.h"

namespace mnemo::tools {

/// `instances`: also the stopping model, every type's count in every home that holds it.
planning::LearnedLikelihood TrainFromHomes(uint64_t first, uint64_t last, size_t* observations, bool instances = false);
/// Writes `model` as a LikelihoodModel in protobuf text format to a new temporary file (what the
/// planner's likelihood_file reads); its path, or "" with `error`. The caller removes it.
std::string WriteModelFile(const planning::LearnedLikelihood& model, std::string* error);
/// The same for a whole policy as the trainer published it (its step-success model included).
std::string WriteModelFile(const records::LikelihoodModel& policy, std::string* error);
/// The planner's receptacle map of a home: from its static map only (grid, furniture).
planning::ReceptacleMap ReceptacleMapOf(const world::Home& home);

}  // namespace mnemo::tools
