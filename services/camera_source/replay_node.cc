#include "replay_node.h"

#include <thread>

#include "camera_source_msg.h"
#include "core/shutdown.h"
#include "dds/convert.h"
#include "memory_ack_wait.h"
#include "tum_replay.h"

namespace mnemo::camera_source {

std::unique_ptr<ReplayNode> ReplayNode::Create(const config::CameraSourceConfig& config, ServiceRuntime& runtime,
                                               std::string* error) {
  std::unique_ptr<ReplayNode> n(new ReplayNode(config, runtime));
  n->edge_ = CameraEdge::Create(n->config_, runtime, config.replay().backpressure(), error);
  if (!n->edge_) return nullptr;
  return n;
}

int ReplayNode::Run() {
  TumSequence seq;
  std::string error;
  if (!LoadTumSequence(config_.replay().path(), config_.replay().max_association_dt_s(), &seq, &error)) {
    rt_.log().error("replay: {}", error);
    std::fprintf(stderr, "camera_source: replay: %s\n", error.c_str());
    return kExitConfigError;
  }
  rt_.log().info("replay: {} frames from {}", seq.entries.size(), config_.replay().path());
  // The camera: a field set in the config wins, then the folder's camera.json, then the defaults.
  const auto& r = config_.replay();
  const bool own = seq.camera.has_value();
  const double fx = r.has_fx() || !own ? r.fx() : seq.camera->fx, fy = r.has_fy() || !own ? r.fy() : seq.camera->fy;
  const double cx = r.has_cx() || !own ? r.cx() : seq.camera->cx, cy = r.has_cy() || !own ? r.cy() : seq.camera->cy;
  const double depth_units_per_m = r.has_depth_units_per_m() || !own ? r.depth_units_per_m() : seq.camera->depth_units_per_m;
  rt_.log().info("replay: camera fx {} fy {} cx {} cy {}, {} depth units per metre{}", fx, fy, cx, cy, depth_units_per_m,
                 own ? " (camera.json)" : "");
  episode_id_ = r.episode_id();
  if (episode_id_.empty()) {
    std::string folder = r.path();
    while (folder.size() > 1 && folder.back() == '/') folder.pop_back();
    episode_id_ = "replay-" + folder.substr(folder.rfind('/') + 1);
  }
  episode_id_ = episode_id_.substr(0, 63);
  rt_.AnnounceReady();
  if (edge_->backpressure()) {
    // Back-pressure: every frame is for the memory, so it waits for one (a frame written before
    // a reader matched reaches nobody).
    const size_t readers = static_cast<size_t>(r.frame_readers());
    if (!edge_->WaitForFrameReaders(readers, std::chrono::seconds(30))) {
      rt_.log().warn("replay: {} of {} frame readers matched within 30 s; replaying anyway", edge_->frame_readers(), readers);
    }
  }
  PublishMap();
  const auto period =
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(1.0 / r.rate_hz()));
  auto next = std::chrono::steady_clock::now();
  uint64_t n = 0;
  TumImages img;
  auto backoff = std::chrono::seconds(1);
  do {
    uint64_t good = 0;
    for (const auto& e : seq.entries) {
      if (ShutdownRequested()) return kExitOk;
      if (!LoadTumImages(e, &img, &error)) {
        rt_.Reject("replay_frames_unreadable", "replay frame", error);
        std::this_thread::sleep_until(next += period);  // a bad frame takes its slot, no more
        continue;
      }
      ++good;
      SimFrame f;
      f.seq = n++;
      f.world_T_camera = e.world_T_camera;
      f.camera.width = img.width;
      f.camera.height = img.height;
      f.camera.fx = fx;
      f.camera.fy = fy;
      f.camera.cx = cx;
      f.camera.cy = cy;
      f.image.width = img.width;
      f.image.height = img.height;
      f.image.rgb = std::move(img.rgb);
      // Depth to millimetres, the unit of every mnemo frame.
      f.image.depth_mm.resize(img.depth.size());
      const double to_mm = 1000.0 / depth_units_per_m;
      for (size_t i = 0; i < img.depth.size(); ++i) {
        f.image.depth_mm[i] = static_cast<uint16_t>(std::min(65535.0, img.depth[i] * to_mm + 0.5));
      }
      const FrameSlot slot = SlotFor(f.seq, 0, static_cast<uint64_t>(config_.sim().frames_in_flight()));
      edge_->WaitForMemory(episode_id_, slot.frame_seq, slot.any_frame);
      edge_->PublishFrame(f, episode_id_);
      rt_.counters().Add("replay_frames");
      edge_->PublishRobotState(CameraRobotStateOf(e.world_T_camera, config_.robot_id(), episode_id_, f.seq));
      std::this_thread::sleep_until(next += period);  // the recording's frame clock
    }
    if (good == 0 && r.loop()) {
      // Nothing readable in a whole pass: try again later, each time later (at most a minute).
      rt_.log().error("replay: no readable frame in {}; retrying in {} s", r.path(), backoff.count());
      for (auto until = std::chrono::steady_clock::now() + backoff; std::chrono::steady_clock::now() < until;) {
        if (ShutdownRequested()) return kExitOk;
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
      backoff = std::min(backoff * 2, std::chrono::seconds(60));
      next = std::chrono::steady_clock::now();
    } else {
      backoff = std::chrono::seconds(1);
    }
    rt_.counters().Add("replay_passes");  // the CLI waits for this and the memory's last ack
  } while (r.loop());
  rt_.log().info("replay finished after {} frames", n);
  WaitForShutdown();
  return kExitOk;
}

void ReplayNode::PublishMap() {
  msg::StaticMap m;
  m.robot_id(config_.robot_id());
  m.episode_id(episode_id_);
  m.home_id(config_.replay().path());
  m.grid().resolution_m(0.05);
  edge_->PublishMap(m);
  edge_->WaitForMemory(episode_id_, 0, true);
}

}  // namespace mnemo::camera_source
