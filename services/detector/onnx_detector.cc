#include "onnx_detector.h"

#include <algorithm>
#include <fstream>

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include "core/paths.h"

namespace mnemo::detector {

struct OnnxDetector::Impl {
  cv::dnn::Net net;
};

OnnxDetector::~OnnxDetector() = default;

std::string OnnxDetector::Name() const {
  return "onnx:" + options_.model.substr(options_.model.rfind('/') + 1);
}

std::unique_ptr<OnnxDetector> OnnxDetector::Load(const OnnxDetectorOptions& o, std::string* error) {
  if (o.model.empty() || o.classes.empty()) {
    *error = "backend ONNX needs onnx { model: FILE classes: FILE }";
    return nullptr;
  }
  if (o.input_width <= 0 || o.input_height <= 0 || o.input_width > 4096 || o.input_height > 4096) {
    *error = "onnx input size must be in [1, 4096] pixels";
    return nullptr;
  }
  std::unique_ptr<OnnxDetector> d(new OnnxDetector());
  d->options_ = o;
  std::ifstream names(o.classes);
  if (!names) {
    *error = o.classes + ": cannot open (the class names, one per line)";
    return nullptr;
  }
  for (std::string line; std::getline(names, line);) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (!line.empty()) d->classes_.push_back(line);
  }
  if (d->classes_.empty()) {
    *error = o.classes + ": no class names";
    return nullptr;
  }
  if (!paths::Exists(o.model)) {
    *error = o.model + ": no such file";
    return nullptr;
  }
  d->impl_ = std::make_unique<Impl>();
  try {
    d->impl_->net = cv::dnn::readNetFromONNX(o.model);
    d->impl_->net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    d->impl_->net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  } catch (const cv::Exception& e) {
    *error = o.model + ": not an ONNX model OpenCV can run: " + e.msg;
    return nullptr;
  }
  if (d->impl_->net.empty()) {
    *error = o.model + ": OpenCV read no network from it";
    return nullptr;
  }
  // One forward pass on a blank image: a model whose output is not [1, 4 + C, N] fails here, at
  // start-up, not on the first frame.
  std::vector<uint8_t> blank(static_cast<size_t>(o.input_width) * o.input_height * 3, 0);
  std::vector<Detection> ignored;
  std::string why;
  if (!d->Detect({o.input_width, o.input_height, blank.data()}, &ignored, &why)) {
    *error = o.model + ": " + why;
    return nullptr;
  }
  return d;
}

bool OnnxDetector::Detect(const Image& image, std::vector<Detection>* out, std::string* error) {
  out->clear();
  cv::Mat output;
  try {
    const cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.rgb));
    // NCHW float, RGB (no swap: the frame is RGB already), stretched to the input size.
    const cv::Mat blob = cv::dnn::blobFromImage(rgb, options_.scale, cv::Size(options_.input_width, options_.input_height),
                                                cv::Scalar(), false, false, CV_32F);
    impl_->net.setInput(blob);
    output = impl_->net.forward();
  } catch (const cv::Exception& e) {
    *error = "forward pass failed: " + e.msg;
    return false;
  }
  const int rows = 4 + static_cast<int>(classes_.size());
  if (output.dims != 3 || output.size[0] != 1 || output.size[1] != rows) {
    std::string shape;
    for (int k = 0; k < output.dims; ++k) shape += (k ? "x" : "") + std::to_string(output.size[k]);
    *error = "output is " + shape + ", not 1x" + std::to_string(rows) + "xN (4 box values and " +
             std::to_string(classes_.size()) + " class scores per candidate)";
    return false;
  }
  const int n = output.size[2];
  const cv::Mat m(rows, n, CV_32F, output.ptr<float>());
  const double sx = static_cast<double>(image.width) / options_.input_width, sy = static_cast<double>(image.height) / options_.input_height;
  std::vector<cv::Rect2d> boxes;
  std::vector<float> scores;
  std::vector<int> ids;
  for (int i = 0; i < n; ++i) {
    int best = 0;
    for (int c = 1; c < static_cast<int>(classes_.size()); ++c) {
      if (m.at<float>(4 + c, i) > m.at<float>(4 + best, i)) best = c;
    }
    const float score = m.at<float>(4 + best, i);
    if (score < options_.min_score) continue;
    const double cx = m.at<float>(0, i) * sx, cy = m.at<float>(1, i) * sy, w = m.at<float>(2, i) * sx, h = m.at<float>(3, i) * sy;
    boxes.emplace_back(cx - w / 2, cy - h / 2, w, h);
    scores.push_back(score);
    ids.push_back(best);
  }
  std::vector<int> keep;
  cv::dnn::NMSBoxes(boxes, scores, options_.min_score, static_cast<float>(options_.nms_iou), keep);
  for (int k : keep) {
    const auto& b = boxes[k];
    Detection d;
    d.label = classes_[ids[k]];
    d.class_id = ids[k];
    d.score = std::min(1.0f, scores[k]);
    d.u_min = std::clamp(static_cast<int>(b.x), 0, image.width - 1);
    d.v_min = std::clamp(static_cast<int>(b.y), 0, image.height - 1);
    d.u_max = std::clamp(static_cast<int>(b.x + b.width), d.u_min, image.width - 1);
    d.v_max = std::clamp(static_cast<int>(b.y + b.height), d.v_min, image.height - 1);
    out->push_back(std::move(d));
  }
  KeepBest(options_.min_score, static_cast<size_t>(options_.max_detections), out);
  return true;
}

}  // namespace mnemo::detector
