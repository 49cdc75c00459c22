#pragma once
// The detector service's config: validated once, and turned into the options of its parts here,
// one name per field from the proto to the core.
#include <memory>
#include <string>

#include "centernet_detector.h"
#include "core/config.h"
#include "depth_mask.h"
#include "detector.h"
#include "mnemo/config/detector.pb.h"
#include "onnx_detector.h"

namespace mnemo::detector {

bool ValidateConfig(const config::DetectorServiceConfig& c, const ConfigLoader& loader, ConfigError* error);

CenternetDetectorOptions CenternetOptionsFrom(const config::DetectorServiceConfig& c);
OnnxDetectorOptions OnnxOptionsFrom(const config::DetectorServiceConfig& c);
DepthMaskOptions DepthMaskOptionsFrom(const config::DepthMaskOptions& c);

/// The configured backend, started (CENTERNET: its model runner is up and has loaded the model)
/// or loaded (ONNX). nullptr with `error` naming the missing or bad file.
std::unique_ptr<Detector> MakeDetector(const config::DetectorServiceConfig& c, std::string* error);

}  // namespace mnemo::detector
