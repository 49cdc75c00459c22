#pragma once
// The trainer service's config: validated once, and turned into the options of its parts here,
// one name per field from the proto to the core (trainer.proto says what each field means).
#include <string>

#include "assigner.h"
#include "core/config.h"
#include "ddaft.h"
#include "mnemo/config/trainer.pb.h"
#include "planning/likelihood.h"

namespace mnemo::trainer {

/// False with `error` naming the first bad field and where it was set.
bool ValidateConfig(const config::TrainerConfig& c, const ConfigLoader& loader, ConfigError* error);

planning::LearnedLikelihood::Options LikelihoodOptionsFrom(const config::TrainerConfig& c);
SamplerOptions SamplerOptionsFrom(const config::EpisodeSource& e);
/// The assigner's options; `run_id` is the run's id (the config's, a resumed run's, or a new one).
AssignerOptions AssignerOptionsFrom(const config::EpisodeSource& e, const std::string& run_id);

}  // namespace mnemo::trainer
