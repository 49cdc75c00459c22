#include "detector_config.h"

#include "core/robot_set.h"

namespace mnemo::detector {

bool ValidateConfig(const config::DetectorServiceConfig& c, const ConfigLoader& loader, ConfigError* error) {
  auto fail = [&](const std::string& f, const std::string& why) {
    *error = loader.ErrorAt(c, f, why);
    return false;
  };
  if (!(c.min_score() >= 0 && c.min_score() <= 1)) return fail("min_score", "must be in [0, 1]");
  if (c.max_detections() < 1 || c.max_detections() > 128) return fail("max_detections", "must be in [1, 128] (the topic's bound)");
  if (c.labels() != "mnemo" && c.labels() != "model") return fail("labels", "must be mnemo or model");
  {
    RobotSet robots;
    std::string bad;
    if (!robots.Parse(c.robots(), &bad)) return fail("robots", bad);
  }
  const auto& n = c.centernet();
  if (!(n.startup_timeout_s() > 0 && n.startup_timeout_s() <= 600)) return fail("centernet.startup_timeout_s", "must be in (0, 600] seconds");
  if (!(n.frame_timeout_s() > 0 && n.frame_timeout_s() <= 600)) return fail("centernet.frame_timeout_s", "must be in (0, 600] seconds");
  if (c.backend() == config::DetectorServiceConfig::ONNX) {
    if (c.onnx().model().empty()) return fail("onnx.model", "is required with backend ONNX");
    if (c.onnx().classes().empty()) return fail("onnx.classes", "is required with backend ONNX");
    if (c.onnx().input_width() < 1 || c.onnx().input_width() > 4096) return fail("onnx.input_width", "must be in [1, 4096]");
    if (c.onnx().input_height() < 1 || c.onnx().input_height() > 4096) return fail("onnx.input_height", "must be in [1, 4096]");
    if (!(c.onnx().scale() > 0)) return fail("onnx.scale", "must be > 0");
    if (!(c.onnx().nms_iou() > 0 && c.onnx().nms_iou() <= 1)) return fail("onnx.nms_iou", "must be in (0, 1]");
  }
  const auto& m = c.depth_mask();
  if (!(m.band_m() >= 0 && m.band_m() <= 2)) return fail("depth_mask.band_m", "must be in [0, 2] metres");
  if (!(m.band_per_m() >= 0 && m.band_per_m() <= 1)) return fail("depth_mask.band_per_m", "must be in [0, 1]");
  if (!(m.min_share() > 0 && m.min_share() <= 1)) return fail("depth_mask.min_share", "must be in (0, 1]");
  return true;
}

CenternetDetectorOptions CenternetOptionsFrom(const config::DetectorServiceConfig& c) {
  CenternetDetectorOptions o;
  o.node = c.centernet().node();
  o.script = c.centernet().script();
  o.model = c.centernet().model();
  o.letterbox = c.centernet().letterbox();
  o.min_score = static_cast<float>(c.min_score());
  o.max_detections = c.max_detections();
  o.startup_timeout = std::chrono::milliseconds(static_cast<int64_t>(c.centernet().startup_timeout_s() * 1000));
  o.frame_timeout = std::chrono::milliseconds(static_cast<int64_t>(c.centernet().frame_timeout_s() * 1000));
  return o;
}

OnnxDetectorOptions OnnxOptionsFrom(const config::DetectorServiceConfig& c) {
  OnnxDetectorOptions o;
  o.model = c.onnx().model();
  o.classes = c.onnx().classes();
  o.input_width = c.onnx().input_width();
  o.input_height = c.onnx().input_height();
  o.scale = c.onnx().scale();
  o.nms_iou = c.onnx().nms_iou();
  o.min_score = static_cast<float>(c.min_score());
  o.max_detections = c.max_detections();
  return o;
}

DepthMaskOptions DepthMaskOptionsFrom(const config::DepthMaskOptions& c) {
  DepthMaskOptions o;
  o.band_m = c.band_m();
  o.band_per_m = c.band_per_m();
  o.min_share = c.min_share();
  return o;
}

std::unique_ptr<Detector> MakeDetector(const config::DetectorServiceConfig& c, std::string* error) {
  if (c.backend() == config::DetectorServiceConfig::ONNX) return OnnxDetector::Load(OnnxOptionsFrom(c), error);
  return CenternetDetector::Start(CenternetOptionsFrom(c), error);
}

}  // namespace mnemo::detector
