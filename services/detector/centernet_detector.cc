#include "centernet_detector.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include <nlohmann/json.hpp>

#include "core/paths.h"

namespace mnemo::detector {

std::string FindExecutable(const std::string& name) {
  if (name.find('/') != std::string::npos) return access(name.c_str(), X_OK) == 0 ? name : "";
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/local/bin:/usr/bin:/bin";
  size_t start = 0;
  while (start <= dirs.size()) {
    size_t end = dirs.find(':', start);
    if (end == std::string::npos) end = dirs.size();
    const std::string candidate = (end > start ? dirs.substr(start, end - start) : ".") + "/" + name;
    if (access(candidate.c_str(), X_OK) == 0) return candidate;
    start = end + 1;
  }
  return "";
}

std::unique_ptr<CenternetDetector> CenternetDetector::Start(const CenternetDetectorOptions& o, std::string* error) {
  const std::string node = FindExecutable(o.node);
  if (node.empty()) {
    *error = "no Node.js '" + o.node + "' (the CENTERNET backend runs its model in Node.js 20: apt-get install nodejs)";
    return nullptr;
  }
  const std::string script = o.script.empty() ? paths::DataPath("detector/detector.js") : o.script;
  if (!paths::Exists(script)) {
    *error = script + ": no such file (the model runner, tools/detector/detector.js)";
    return nullptr;
  }
  const std::string dir = script.substr(0, script.rfind('/') + 1);
  if (!paths::Exists(dir + "node_modules/@vladmandic/human")) {
    *error = dir + "node_modules: the model runner's packages are missing (run `npm ci` in " + dir + ")";
    return nullptr;
  }
  std::unique_ptr<CenternetDetector> d(new CenternetDetector());
  d->options_ = o;
  Subprocess::Options so;
  so.argv = {node, script, "--min-score=" + std::to_string(o.min_score), "--max-det=" + std::to_string(o.max_detections)};
  if (!o.model.empty()) so.argv.push_back("--model=" + o.model);
  if (o.letterbox) so.argv.push_back("--letterbox");
  so.pipe_stdin = true;
  so.max_lines = 64;
  d->runner_ = Subprocess::Start(so, error);
  if (!d->runner_) return nullptr;
  std::string line;
  if (!d->NextJson(o.startup_timeout, &line)) {
    *error = "the model runner " + script + " was not ready within " + std::to_string(o.startup_timeout.count() / 1000) +
             " s" + (d->notes_.empty() ? "" : ": " + d->notes_);
    return nullptr;
  }
  const auto j = nlohmann::json::parse(line, nullptr, false);
  if (j.contains("error")) {
    *error = "the model runner could not start: " + j["error"].get<std::string>();
    return nullptr;
  }
  if (!j.value("ready", false)) {
    *error = "the model runner said '" + line + "' instead of that it was ready";
    return nullptr;
  }
  d->ready_line_ = line;
  return d;
}

bool CenternetDetector::NextJson(std::chrono::milliseconds timeout, std::string* line) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0 || !runner_->NextLine(&cursor_, line, left)) return false;
    if (!line->empty() && line->front() == '{') return true;
    notes_ = *line;  // a diagnostic (Node's own warnings, a stack trace)
  }
}

bool CenternetDetector::Detect(const Image& image, std::vector<Detection>* out, std::string* error) {
  out->clear();
  const uint32_t id = next_id_++;
  const uint32_t bytes = static_cast<uint32_t>(image.width) * image.height * 3;
  const uint32_t header[4] = {bytes, static_cast<uint32_t>(image.width), static_cast<uint32_t>(image.height), id};
  if (!runner_->WriteStdin(header, sizeof(header)) || !runner_->WriteStdin(image.rgb, bytes)) {
    *error = "the model runner exited" + (notes_.empty() ? std::string() : ": " + notes_);
    return false;
  }
  std::string line;
  if (!NextJson(options_.frame_timeout, &line)) {
    *error = "no answer from the model runner within " + std::to_string(options_.frame_timeout.count() / 1000) + " s" +
             (notes_.empty() ? "" : ": " + notes_);
    return false;
  }
  const auto j = nlohmann::json::parse(line, nullptr, false);
  if (!j.is_object() || j.value("id", -1) != static_cast<int64_t>(id)) {
    *error = "the model runner answered out of order: " + line.substr(0, 200);
    return false;
  }
  if (j.contains("error")) {
    *error = "the model runner: " + j["error"].get<std::string>();
    return false;
  }
  for (const auto& d : j.value("detections", nlohmann::json::array())) {
    const auto& b = d["box"];  // [x1, y1, x2, y2], x2 and y2 exclusive, frame pixels
    Detection det;
    det.label = d.value("label", "");
    det.class_id = d.value("coco_id", -1);
    det.score = d.value("score", 0.0f);
    det.u_min = std::clamp(static_cast<int>(std::floor(b[0].get<double>())), 0, image.width - 1);
    det.v_min = std::clamp(static_cast<int>(std::floor(b[1].get<double>())), 0, image.height - 1);
    det.u_max = std::clamp(static_cast<int>(std::ceil(b[2].get<double>())) - 1, det.u_min, image.width - 1);
    det.v_max = std::clamp(static_cast<int>(std::ceil(b[3].get<double>())) - 1, det.v_min, image.height - 1);
    out->push_back(std::move(det));
  }
  return true;
}

}  // namespace mnemo::detector
