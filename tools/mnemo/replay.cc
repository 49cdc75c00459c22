#include "replay.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <mutex>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "bench_util.h"
#include "core/domain_lease.h"
#include "core/shutdown.h"
#include "dds/convert.h"
#include "dds/endpoint.h"
#include "dds/health_publisher.h"
#include "dds/topics.h"
#include "mnemo/msg/healthPubSubTypes.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/perceptionPubSubTypes.h"
#include "stack.h"
#include "tum_replay.h"

namespace mnemo::tools {
namespace {

using namespace std::chrono_literals;

// What the CLI hears while the replay runs.
struct Listener {
  std::mutex mutex;
  std::condition_variable cv;
  std::string robot;
  std::optional<msg::MemoryState> state;
  std::map<uint32_t, std::vector<Eigen::Vector3d>> history;
  std::map<uint32_t, uint32_t> observations;  // each entity's, in the last state
  std::map<std::string, msg::Health> health;  // by service
  std::vector<double> inference_ms;
  size_t detections = 0;
  std::map<uint64_t, std::vector<ReplayDetection>> frame_detections;

  // The state after each frame: an entity whose observations grew was seen in it, and its
  // centroid then is one point of its history.
  void OnState(const msg::MemoryState& m) {
    if (m.robot_id() != robot) return;
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& e : m.entities()) {
      if (e.is_static()) continue;
      auto& seen = observations[e.id()];
      if (e.observations() > seen) history[e.id()].push_back(dds::FromMsg(e.centroid()));
      seen = e.observations();
    }
    state = m;
    cv.notify_all();
  }
  void OnDetections(const msg::Detections& d) {
    if (d.robot_id() != robot) return;
    std::lock_guard<std::mutex> lock(mutex);
    inference_ms.push_back(d.inference_ms());
    detections += d.detections().size();
    auto& frame = frame_detections[d.frame_seq()];
    frame.clear();
    for (const auto& x : d.detections()) {
      frame.push_back({x.label().to_string(), x.score(), x.u_min(), x.v_min(), x.u_max(), x.v_max(),
                       std::vector<uint32_t>(x.mask_rle().begin(), x.mask_rle().end())});
    }
  }
  void OnHealth(const msg::Health& h) {
    std::lock_guard<std::mutex> lock(mutex);
    health[h.service()] = h;
    cv.notify_all();
  }
};

// What the memory and the detector made of the pass, from the listener (its lock held).
void TakeResult(Listener& l, ReplayResult* r) {
  r->frames_published = static_cast<size_t>(dds::CounterIn(l.health["camera_source"], "replay_frames"));
  r->last_frame_consumed = l.state ? l.state->frame_seq() : 0;
  if (l.state) {
    for (const auto& e : l.state->entities()) {
      if (e.is_static()) continue;
      ReplayEntity re;
      re.id = e.id();
      re.name = e.name();
      re.category = e.category();
      re.centroid = dds::FromMsg(e.centroid());
      re.observations = e.observations();
      re.confidence = e.confidence();
      re.history = l.history[e.id()];
      r->entities[e.id()] = re;
    }
  }
  r->inference_ms = l.inference_ms;
  r->frame_detections = l.frame_detections;
  r->detections = l.detections;
}

// Every service's counters, once each has sent a health sample after the pass (health goes out
// once a second: the counters of the last frames are in the next samples).
void TakeCounters(Listener& l, ReplayResult* r) {
  r->counters = nlohmann::json::object();
  std::unique_lock<std::mutex> wait(l.mutex);
  const auto since = dds::NowTime();
  l.cv.wait_for(wait, 3s, [&] {
    for (const char* s : {"memory", "detector", "camera_source"}) {
      auto it = l.health.find(s);
      if (it == l.health.end() || it->second.stamp().sec() <= since.sec()) return false;
    }
    return true;
  });
  for (const auto& [service, h] : l.health) {
    nlohmann::json c = nlohmann::json::object();
    for (const auto& kv : h.counters()) c[kv.name()] = kv.value();
    r->counters[service] = c;
  }
}

}  // namespace

bool RunReplay(const ReplayOptions& o, ReplayResult* r, std::string* error) {
  camera_source::TumSequence seq;
  if (!camera_source::LoadTumSequence(o.sequence, 0.02, &seq, error)) return false;
  *r = ReplayResult{};
  r->sequence = o.sequence;
  for (const auto& e : seq.entries) r->trajectory.push_back(e.world_T_camera);

  // The CLI listens before any frame goes out: the detections and states of a short recording
  // would otherwise pass before its readers matched (they are volatile). So the domain is leased
  // here, the readers made first, and camera_source started only once they hear the others.
  std::unique_ptr<DomainLease> lease;
  int domain = o.domain;
  if (domain < 0) {
    lease = DomainLease::Acquire(error);
    if (!lease) return false;
    domain = lease->domain_id();
  }
  dds::ParticipantOptions po;
  po.domain_id = domain;
  po.name = "mnemo/cli";
  auto participant = dds::Participant::Create(po, error);
  if (!participant) return false;
  Listener l;
  l.robot = o.robot_id;
  using namespace dds::topics;
  auto state = dds::Reader<msg::MemoryStatePubSubType>::Create(*participant, kMemoryState, [&](const auto& m) { l.OnState(m); }, error);
  auto detections =
      dds::Reader<msg::DetectionsPubSubType>::Create(*participant, kDetections, [&](const auto& d) { l.OnDetections(d); }, error);
  auto health = dds::Reader<msg::HealthPubSubType>::Create(*participant, kHealth, [&](const auto& h) { l.OnHealth(h); }, error);
  if (!state || !detections || !health) return false;

  StackOptions so;
  so.domain = domain;
  so.log_level = o.log_level;
  so.echo_services = o.echo_services;
  so.service_configs = o.service_configs;
  so.service_overrides = o.service_overrides;
  // A real detector's partial views of a large object are no move (memory.proto's
  // moved_extent_share); the simulation keeps 0.
  so.launch = {{"memory", {"--set", "moved_extent_share=0.5"}}, {"detector", {"--set", "robots=" + o.robot_id}}};
  auto consumers = Stack::Start(so, error);
  if (!consumers) return false;
  if (!state->WaitForMatched(1, 30s) || !detections->WaitForMatched(1, 30s)) {
    *error = "the memory and the detector did not match the CLI within 30 s";
    return false;
  }
  so.launch = {{"camera_source",
                {"--set", "backend=REPLAY", "--set", "robot_id=" + o.robot_id, "--set", "replay.path=" + o.sequence, "--set",
                 std::string("replay.backpressure=") + (o.realtime ? "false" : "true"), "--set", "replay.loop=false",
                 "--set", "replay.frame_readers=2"}}};  // the memory and the detector
  auto camera = Stack::Start(so, error);
  if (!camera) return false;

  // Done when the camera finished its pass and the memory consumed the pass's last frame.
  const auto t0 = std::chrono::steady_clock::now();
  std::unique_lock<std::mutex> lock(l.mutex);
  const bool done = l.cv.wait_for(lock, o.timeout, [&] {
    if (ShutdownRequested()) return true;
    auto cam = l.health.find("camera_source");
    if (cam == l.health.end() || dds::CounterIn(cam->second, "replay_passes") < 1) return false;
    const int64_t published = dds::CounterIn(cam->second, "replay_frames");
    return published == 0 || (l.state && l.state->frame_seq() + 1 >= static_cast<uint64_t>(published));
  });
  r->wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!done || ShutdownRequested()) {
    *error = ShutdownRequested() ? "stopped" : "the replay did not finish within " + std::to_string(o.timeout.count()) + " s";
    return false;
  }
  TakeResult(l, r);
  lock.unlock();
  TakeCounters(l, r);
  state.reset();
  detections.reset();
  health.reset();
  participant.reset();
  const int camera_rc = camera->Stop();
  if (consumers->Stop() != 0 || camera_rc != 0) {
    *error = "a service did not stop cleanly";
    return false;
  }
  return true;
}

nlohmann::json ReplayJson(const ReplayResult& r) {
  nlohmann::json entities = nlohmann::json::array();
  for (const auto& [id, e] : r.entities) {
    // How far the entity's centroid was, after each view that saw it, from where it ends.
    std::vector<double> spread, settled;
    for (size_t k = 0; k < e.history.size(); ++k) {
      spread.push_back(100 * (e.history[k] - e.centroid).norm());
      if (k >= 3) settled.push_back(spread.back());
    }
    entities.push_back({{"id", id}, {"name", e.name}, {"category", e.category},
                        {"centroid_m", {e.centroid.x(), e.centroid.y(), e.centroid.z()}}, {"observations", e.observations},
                        {"confidence", e.confidence}, {"views", e.history.size()},
                        {"centroid_spread_cm", {{"p50", Percentile(spread, 0.5)}, {"p90", Percentile(spread, 0.9)},
                                                {"max", spread.empty() ? 0.0 : *std::max_element(spread.begin(), spread.end())},
                                                {"max_after_3_views", settled.empty() ? 0.0 : *std::max_element(settled.begin(), settled.end())}}}});
  }
  auto counter = [&](const char* service, const char* name) {
    return r.counters.contains(service) ? r.counters[service].value(name, int64_t{0}) : int64_t{0};
  };
  return {{"job", "run"},
          {"mode", "replay"},
          {"sequence", r.sequence},
          {"frames", {{"in_folder", r.trajectory.size()}, {"published", r.frames_published},
                      {"applied_with_detections", counter("memory", "frames_with_joined_detections")},
                      {"without_detections", counter("memory", "frames_without_detections")},
                      {"lost", counter("memory", "frames_lost")}, {"dropped", counter("memory", "frames_dropped")},
                      {"skipped_by_a_busy_detector", counter("detector", "frames_skipped_busy")}}},
          {"detector", {{"frames", r.inference_ms.size()}, {"detections", r.detections},
                        {"inference_ms", Summary(r.inference_ms)},
                        {"frames_per_s_one_process", r.inference_ms.empty() ? 0.0 : 1000.0 / Percentile(r.inference_ms, 0.5)},
                        {"detections_without_frame", counter("memory", "detections_without_frame")}}},
          {"memory", {{"update_ms_mean", counter("memory", "frames") > 0
                                             ? counter("memory", "update_us") / 1000.0 / counter("memory", "frames")
                                             : 0.0},
                      {"entities", entities}}},
          {"wall_s", r.wall_s},
          {"service_counters", r.counters}};
}

bool WriteReplayReport(const std::string& dir, const ReplayResult& r, std::string* error) {
  if (mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST) {
    *error = "cannot create " + dir;
    return false;
  }
  // Top-down, world x right and y up, framed on the path and the entities with a 0.5 m margin.
  std::vector<Eigen::Vector2d> pts;
  for (const auto& p : r.trajectory) pts.push_back(p.translation().head<2>());
  for (const auto& [id, e] : r.entities) pts.push_back(e.centroid.head<2>());
  if (pts.empty()) pts.push_back(Eigen::Vector2d::Zero());
  Eigen::Vector2d lo = pts[0], hi = pts[0];
  for (const auto& p : pts) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  lo -= Eigen::Vector2d(0.5, 0.5);
  hi += Eigen::Vector2d(0.5, 0.5);
  const double px_per_m = 150;
  const int margin = 40;
  const int w = static_cast<int>((hi.x() - lo.x()) * px_per_m) + 2 * margin, h = static_cast<int>((hi.y() - lo.y()) * px_per_m) + 2 * margin;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  auto to_px = [&](const Eigen::Vector2d& p) {
    return cv::Point(margin + static_cast<int>((p.x() - lo.x()) * px_per_m), h - margin - static_cast<int>((p.y() - lo.y()) * px_per_m));
  };
  for (size_t k = 1; k < r.trajectory.size(); ++k) {
    cv::line(img, to_px(r.trajectory[k - 1].translation().head<2>()), to_px(r.trajectory[k].translation().head<2>()),
             cv::Scalar(200, 120, 40), 2, cv::LINE_AA);
  }
  if (!r.trajectory.empty()) {
    // Where the camera looked, every 10th frame.
    for (size_t k = 0; k < r.trajectory.size(); k += 10) {
      const Eigen::Vector3d c = r.trajectory[k].translation(), f = c + 0.3 * r.trajectory[k].linear().col(2);
      cv::arrowedLine(img, to_px(c.head<2>()), to_px(f.head<2>()), cv::Scalar(200, 160, 100), 1, cv::LINE_AA, 0, 0.3);
    }
    cv::circle(img, to_px(r.trajectory.front().translation().head<2>()), 5, cv::Scalar(40, 160, 40), cv::FILLED);
  }
  for (const auto& [id, e] : r.entities) {
    const cv::Point c = to_px(e.centroid.head<2>());
    cv::drawMarker(img, c, cv::Scalar(30, 30, 200), cv::MARKER_CROSS, 14, 2);
    cv::putText(img, e.name, c + cv::Point(8, -6), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(30, 30, 160), 1, cv::LINE_AA);
  }
  cv::line(img, cv::Point(margin, h - 15), cv::Point(margin + static_cast<int>(px_per_m), h - 15), cv::Scalar(0, 0, 0), 2);
  cv::putText(img, "1 m", cv::Point(margin + static_cast<int>(px_per_m) + 6, h - 10), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, "camera path (start: green), entities: red", cv::Point(margin, 22), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
  if (!cv::imwrite(dir + "/map.png", img)) {
    *error = "cannot write " + dir + "/map.png";
    return false;
  }
  const auto j = ReplayJson(r);
  std::ofstream(dir + "/report.json") << j.dump(2) << "\n";
  std::ofstream html(dir + "/index.html");
  html << "<!doctype html><html><head><meta charset=\"utf-8\"><title>mnemo replay</title></head><body>\n"
       << "<h1>mnemo replay</h1><p>" << r.sequence << ": " << r.frames_published << " frames, " << r.entities.size()
       << " entities</p>\n<img src=\"map.png\" alt=\"map\">\n<table border=\"1\"><tr><th>entity</th><th>category</th>"
       << "<th>x, y, z (m)</th><th>observations</th><th>confidence</th></tr>\n";
  for (const auto& [id, e] : r.entities) {
    char c[96];
    std::snprintf(c, sizeof c, "%.2f, %.2f, %.2f", e.centroid.x(), e.centroid.y(), e.centroid.z());
    html << "<tr><td>" << e.name << "</td><td>" << e.category << "</td><td>" << c << "</td><td>" << e.observations
         << "</td><td>" << e.confidence << "</td></tr>\n";
  }
  html << "</table><p>Numbers: <a href=\"report.json\">report.json</a></p></body></html>\n";
  if (!html) {
    *error = "cannot write " + dir + "/index.html";
    return false;
  }
  return true;
}

}  // namespace mnemo::tools
