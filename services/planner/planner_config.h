#pragma once
// The planner service's config: validated once, and turned into the options of its parts here,
// one name per field from the proto to the core (planner.proto says what each field means).
#include <memory>
#include <optional>
#include <string>

#include "core/config.h"
#include "mnemo/config/planner.pb.h"
#include "mnemo/records/likelihood.pb.h"
#include "planning/likelihood.h"
#include "task_planner.h"

namespace mnemo::planner {

/// False with `error` naming the first bad field and where it was set.
bool ValidateConfig(const config::PlannerConfig& c, const ConfigLoader& loader, ConfigError* error);

/// The task planner's options from a validated config. A demonstrator searches by the oracle
/// (the privileged ground truth), never by its likelihoods.
PlannerOptions PlannerOptionsFrom(const config::PlannerConfig& c);

/// What the planner plans with before the trainer's first policy update.
struct StartingPolicy {
  std::shared_ptr<const planning::LikelihoodProvider> likelihood;
  /// The LikelihoodModel read from likelihood_file (learned, llm): its step-success model too.
  std::optional<records::LikelihoodModel> model;
};

/// `table`: likelihood_file's table; `learned` or `llm` with a likelihood_file: the
/// LikelihoodModel in it (text format); otherwise uniform at uniform_p (learned without a file
/// starts uniform until the trainer's first update). False with `error` naming the file.
bool StartingPolicyFrom(const config::PlannerConfig& c, StartingPolicy* out, std::string* error);

}  // namespace mnemo::planner
