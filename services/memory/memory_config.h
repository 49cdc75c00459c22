#pragma once
// The memory service's config: validated once, and turned into the options of its parts here,
// one name per field from the proto to the core (memory.proto says what each field means).
// `mnemo bench memory` builds its proposer from the same defaults.
#include <memory>
#include <string>

#include "core/config.h"
#include "detections.h"
#include "geometric_proposer.h"
#include "mnemo/config/memory.pb.h"
#include "vlm_proposer.h"

namespace mnemo::memory {

/// False with `error` naming the first bad field and where it was set. Creates state_dir when
/// it does not exist (a memory that cannot save must not start).
bool ValidateConfig(const config::MemoryConfig& c, const ConfigLoader& loader, ConfigError* error);

ProposerOptions ProposerOptionsFrom(const config::MemoryConfig& c);
/// The label model in `path` (a LikelihoodModel in protobuf text format: its perception model's
/// labels); nullptr with `error` naming the file and what is wrong.
std::shared_ptr<const planning::LabelModel> LoadLabelModel(const std::string& path, std::string* error);
DetectionJoinOptions DetectionJoinOptionsFrom(const config::MemoryConfig& c);
VlmOptions VlmOptionsFrom(const config::MemoryConfig& c);

}  // namespace mnemo::memory
