#pragma once
// camera_source's config: validated once, and turned into the simulator's options here, one name
// per field from the proto to the core (camera_source.proto says what each field means).
#include "core/config.h"
#include "mnemo/config/camera_source.pb.h"
#include "sim_source.h"

namespace mnemo::camera_source {

/// Checks the config but for the ROS2 backend's part (ValidateRos2Backend, at the DDS edge: it
/// reads the participant's naming); the error names the field and the line that set it.
bool ValidateConfig(const config::CameraSourceConfig& c, const ConfigLoader& loader, ConfigError* error);

/// The simulator's options from a validated config (a detector preset with its overrides).
SimOptions SimOptionsFrom(const config::CameraSourceConfig& c);

}  // namespace mnemo::camera_source
