#pragma once
// The feedback service's config: validated once, and turned into the collector's options here,
// one name per field from the proto to the core (feedback.proto says what each field means).
#include "collector.h"
#include "core/config.h"
#include "mnemo/config/feedback.pb.h"

namespace mnemo::feedback {

/// False with `error` naming the first bad field and where it was set.
bool ValidateConfig(const config::FeedbackConfig& c, const ConfigLoader& loader, ConfigError* error);

CollectorOptions CollectorOptionsFrom(const config::FeedbackConfig& c);

}  // namespace mnemo::feedback
