#include "export_epm.h"

#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>
#include <map>
#include <tuple>

#include <fastdds/rtps/common/SerializedPayload.h>
#include <nlohmann/json.hpp>

#include "dds/convert.h"
#include "ddaft.h"
#include "epm_dataset.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/perceptionPubSubTypes.h"
#include "mnemo/msg/sensorPubSubTypes.h"
#include "record/mcap.h"
#include "vlm_proposer.h"

namespace mnemo::tools {
namespace {

using nlohmann::json;
using Key = std::pair<std::string, std::string>;                  // robot, episode
using FrameKey = std::tuple<std::string, std::string, uint64_t>;  // robot, episode, seq

// This build's types decode the recording (mnemo record writes the CDR the writers sent). A
// payload that is not such a sample is refused, never read past.
template <class PubSub, class T>
bool FromCdr(const mcap::Message& m, T* out) {
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(m.size));
  std::memcpy(payload.data, m.data, m.size);
  payload.length = static_cast<uint32_t>(m.size);
  PubSub type;
  try {
    return type.deserialize(&payload, out);
  } catch (...) {
    return false;
  }
}

template <class T>
struct Timed {
  uint64_t publish_ns = 0;  // the writer's source timestamp: one clock for one memory's update and state
  T msg;
};

struct FrameData {
  std::string image;  // path relative to the output folder
  std::vector<uint8_t> jpeg;  // written there only when a row uses the frame
  msg::Pose pose;
  msg::CameraIntrinsics k;
  std::vector<memory::DetectionView> detections;
};

std::string FileSafe(const std::string& s) {
  std::string out = s;
  for (char& c : out) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '.') c = '_';
  }
  return out;
}

std::vector<memory::DetectionView> ViewsOf(const std::vector<msg::Detection>& d) {
  std::vector<memory::DetectionView> out;
  for (const auto& x : d) out.push_back({x.label().to_string(), x.score(), x.u_min(), x.v_min(), x.u_max(), x.v_max(), x.mask_value()});
  return out;
}

// The memory a state describes, as the vlm proposer reads it (MemoryText needs the entities only).
memory::Memory MemoryOf(const msg::MemoryState& s) {
  std::map<uint32_t, memory::Entity> entities;
  uint32_t next_id = 0;
  for (const auto& x : s.entities()) {
    memory::Entity e;
    e.id = x.id();
    e.name = x.name();
    e.category = x.category();
    e.centroid = dds::FromMsg(x.centroid());
    e.state = ParseEntityState(x.state()).value_or(EntityState::kNone);
    if (!x.relations().empty()) {
      e.relation = x.relations()[0].predicate();
      e.target = x.relations()[0].target();
    }
    e.is_static = x.is_static();
    e.observations = x.observations();
    e.confidence = x.confidence();
    entities[e.id] = e;
    next_id = std::max(next_id, e.id + 1);
  }
  memory::Memory m;
  m.Restore({}, std::move(entities), next_id, s.version());
  return m;
}

std::vector<memory::Op> OpsOf(const msg::MemoryUpdate& u, std::vector<Eigen::Vector3d>* positions) {
  std::vector<memory::Op> ops;
  for (const auto& o : u.ops()) {
    positions->push_back(dds::FromMsg(o.position()));
    memory::Op op;
    op.kind = static_cast<memory::OpKind>(o.kind());
    op.id = o.entity_id();
    op.u = o.u();
    op.v = o.v();
    op.description = o.description();
    ops.push_back(std::move(op));
  }
  return ops;
}

// The request as chat messages in the form TRL's vision SFT reads: content parts, the image a
// placeholder for the row's "images" entry.
json MessagesOf(const llm::Request& r) {
  json out = json::array();
  for (const auto& m : r.messages) {
    json parts = json::array();
    for (const auto& p : m.parts) parts.push_back(p.image_jpeg.empty() ? json{{"type", "text"}, {"text", p.text}} : json{{"type", "image"}});
    out.push_back({{"role", m.role}, {"content", parts}});
  }
  return out;
}

struct Recorded {
  std::map<FrameKey, FrameData> frames;
  std::map<std::pair<std::string, uint64_t>, std::vector<memory::DetectionView>> detections;  // robot, seq
  std::map<Key, std::vector<Timed<msg::MemoryState>>> states;
  std::map<Key, std::vector<Timed<msg::MemoryUpdate>>> updates;
};

// `m` as PubSubType's message, or false with `bad` naming the topic and the type it is not.
template <class PubSubType>
bool Decode(const mcap::Message& m, const std::string& topic, const char* type, typename PubSubType::type* out, std::string* bad) {
  if (FromCdr<PubSubType>(m, out)) return true;
  *bad = "a message on " + topic + " is not a " + type;
  return false;
}

bool ReadRecording(const EpmExportOptions& o, Recorded* rec, std::string* error) {
  std::map<uint16_t, std::string> topic_of;
  std::string bad;
  mcap::ReadCallbacks cb;
  cb.on_channel = [&](const mcap::Channel& c) { topic_of[c.id] = c.topic; };
  cb.on_message = [&](const mcap::Message& m) {
    const std::string& topic = topic_of[m.channel_id];
    if (topic == "mnemo/camera/frames_compressed") {
      msg::CompressedFrame f;
      if (!Decode<msg::CompressedFramePubSubType>(m, topic, "CompressedFrame", &f, &bad)) return false;
      if (f.color_format() != "jpeg") return true;  // nothing a VLM is sent
      FrameData d;
      d.image = "epm_frames/" + FileSafe(f.episode_id()) + "_" + std::to_string(f.seq()) + ".jpg";
      d.jpeg = std::move(f.color());
      d.pose = f.world_T_camera();
      d.k = f.intrinsics();
      d.detections = ViewsOf(f.detections());
      rec->frames[{f.robot_id(), f.episode_id(), f.seq()}] = std::move(d);
    } else if (topic == "mnemo/perception/detections") {
      msg::Detections d;
      if (!Decode<msg::DetectionsPubSubType>(m, topic, "Detections", &d, &bad)) return false;
      auto& v = rec->detections[{d.robot_id().to_string(), d.frame_seq()}];
      for (const auto& x : d.detections()) v.push_back({x.label().to_string(), x.score(), x.u_min(), x.v_min(), x.u_max(), x.v_max(), 0});
    } else if (topic == "mnemo/memory/state") {
      Timed<msg::MemoryState> s{m.publish_time, {}};
      if (!Decode<msg::MemoryStatePubSubType>(m, topic, "MemoryState", &s.msg, &bad)) return false;
      rec->states[{s.msg.robot_id(), s.msg.episode_id()}].push_back(std::move(s));
    } else if (topic == "mnemo/memory/updates") {
      Timed<msg::MemoryUpdate> u{m.publish_time, {}};
      if (!Decode<msg::MemoryUpdatePubSubType>(m, topic, "MemoryUpdate", &u.msg, &bad)) return false;
      rec->updates[{u.msg.robot_id(), u.msg.episode_id()}].push_back(std::move(u));
    }
    return true;
  };
  mcap::ReadSummary summary;
  if (!mcap::ReadFile(o.recording, cb, /*allow_truncated=*/true, &summary, error)) {
    if (error->find(o.recording) == std::string::npos) *error = o.recording + ": " + *error;
    return false;
  }
  if (!bad.empty()) {
    *error = o.recording + ": " + bad;
    return false;
  }
  auto by_time = [](const auto& a, const auto& b) { return a.publish_ns < b.publish_ns; };
  for (auto& [k, v] : rec->states) std::stable_sort(v.begin(), v.end(), by_time);
  for (auto& [k, v] : rec->updates) std::stable_sort(v.begin(), v.end(), by_time);
  return true;
}

// Each stored episode's corrections, verdict and DDAFT weight (its home's sampling probability
// over the homes' mean: 1 for a home sampled as often as uniform sampling would).
struct EpisodeFeedback {
  memory::LabelFeedback labels;
  bool has_outcome = false, success = false;
  double weight = 1.0;
};

bool FeedbackOf(store::EpisodeStore* store, double temperature, std::map<std::string, EpisodeFeedback>* out, std::string* error) {
  if (!store) return true;
  std::map<std::string, uint64_t> home_of;
  std::vector<std::pair<uint64_t, bool>> results;
  const bool ok = store->ForEachEpisode(
      [&](const records::EpisodeRecord& r) {
        EpisodeFeedback& f = (*out)[r.episode_id()];
        f.labels = memory::LabelFeedbackOf(r);
        f.has_outcome = r.has_outcome();
        f.success = r.outcome().success();
        if (r.has_home_seed()) {
          home_of[r.episode_id()] = r.home_seed();
          if (r.complete()) results.push_back({r.home_seed(), r.outcome().success()});
        }
        return true;
      },
      error);
  if (!ok) return false;
  std::map<uint64_t, size_t> index;
  std::vector<trainer::EpisodeSpec> specs;
  for (const auto& [episode, home] : home_of) {
    if (index.emplace(home, specs.size()).second) specs.push_back({home, 0});
  }
  if (specs.empty()) return true;
  trainer::EpisodePool pool(specs, {trainer::Sampling::kDdaft, temperature});
  for (const auto& [home, success] : results) pool.Record(index[home], success);
  const std::vector<double> p = pool.Probabilities();
  for (const auto& [episode, home] : home_of) (*out)[episode].weight = p[index[home]] * static_cast<double>(p.size());
  return true;
}

}  // namespace

bool ExportEpm(const EpmExportOptions& o, store::EpisodeStore* store, EpmExportCounts* n, std::string* error) {
  *n = {};
  if (!(o.temperature > 0)) {
    *error = "--temperature must be > 0";
    return false;
  }
  const std::string frames_dir = o.out_dir + "/epm_frames";
  if (mkdir(frames_dir.c_str(), 0755) != 0 && errno != EEXIST) {
    *error = frames_dir + ": cannot create";
    return false;
  }
  Recorded rec;
  if (!ReadRecording(o, &rec, error)) return false;
  std::map<std::string, EpisodeFeedback> feedback;
  if (!FeedbackOf(store, o.temperature, &feedback, error)) return false;

  const std::string path = o.out_dir + "/epm.jsonl";
  std::ofstream out(path, std::ios::trunc);
  if (!out) {
    *error = path + ": cannot write";
    return false;
  }
  const memory::VlmProposer proposer(nullptr, memory::VlmOptions{});
  for (const auto& [key, updates] : rec.updates) {
    const auto& [robot, episode] = key;
    ++n->episodes;
    const auto fb = feedback.find(episode);
    // Ops outside any episode (frames before a robot's first task) have no record to look for.
    if (store && fb == feedback.end() && !episode.empty()) ++n->episodes_without_record;
    if (fb != feedback.end() && !fb->second.labels.empty()) ++n->episodes_with_feedback;
    const auto& states = rec.states[key];
    uint64_t previous_seq = 0;  // the frame of the update before this one (0: none)
    for (const auto& u : updates) {
      ++n->updates;
      const uint64_t seq = u.msg.frame_seq();
      const uint64_t before_seq = previous_seq;
      previous_seq = seq;
      const auto frame = rec.frames.find({robot, episode, seq});
      if (frame == rec.frames.end()) {
        ++n->no_frame;
        continue;
      }
      // The memory before the frame: the newest state written before its update. One written
      // before the previous update's frame was consumed means the recorder lost the states between.
      const auto after = std::lower_bound(states.begin(), states.end(), u.publish_ns,
                                          [](const auto& s, uint64_t t) { return s.publish_ns < t; });
      if (after == states.begin() || std::prev(after)->msg.frame_seq() >= seq || std::prev(after)->msg.frame_seq() < before_seq) {
        ++n->no_memory_before;
        continue;
      }
      const msg::MemoryState& before = std::prev(after)->msg;
      const FrameData& f = frame->second;
      memory::FrameView view;
      view.width = static_cast<int>(f.k.width());
      view.height = static_cast<int>(f.k.height());
      view.fx = f.k.fx();
      view.fy = f.k.fy();
      view.cx = f.k.cx();
      view.cy = f.k.cy();
      view.world_T_camera = dds::FromMsg(f.pose);
      view.seq = seq;
      auto detections = f.detections;
      if (detections.empty()) {
        const auto d = rec.detections.find({robot, seq});
        if (d != rec.detections.end()) detections = d->second;
      }
      const memory::Memory m = MemoryOf(before);
      const llm::Request request = proposer.BuildRequest(m, view, /*jpeg=*/"image", detections);
      std::vector<Eigen::Vector3d> positions;
      int inexpressible = 0;
      const std::vector<memory::Op> ops = memory::ExpressibleOps(OpsOf(u.msg, &positions), positions, view, &inexpressible);
      n->inexpressible += inexpressible;
      const memory::CorrectedOps corrected =
          fb == feedback.end() ? memory::CorrectOps(ops, {}) : memory::CorrectOps(ops, fb->second.labels);
      n->relabelled += corrected.relabelled;
      n->dropped += corrected.dropped;
      const std::string answer = memory::FormatOps(corrected.ops);
      json messages = MessagesOf(request);
      messages.push_back({{"role", "assistant"}, {"content", json::array({{{"type", "text"}, {"text", answer}}})}});
      const Eigen::Vector3d p = view.world_T_camera.translation();
      const Eigen::Quaterniond q(view.world_T_camera.linear());
      json row = {{"episode_id", episode},
                  {"robot_id", robot},
                  {"frame_seq", seq},
                  {"images", json::array({f.image})},
                  {"width", view.width},
                  {"height", view.height},
                  {"camera_pose", {{"frame", "world"}, {"position_m", {p.x(), p.y(), p.z()}}, {"orientation_xyzw", {q.x(), q.y(), q.z(), q.w()}}}},
                  {"intrinsics", {{"fx", view.fx}, {"fy", view.fy}, {"cx", view.cx}, {"cy", view.cy}}},
                  {"memory_before", memory::VlmProposer::MemoryText(m)},
                  {"messages", messages},
                  {"ops", answer},
                  {"ops_as_run", memory::FormatOps(ops)},
                  {"corrections", {{"relabelled", corrected.relabelled}, {"dropped", corrected.dropped}, {"inexpressible", inexpressible}}},
                  {"weight", fb == feedback.end() ? 1.0 : fb->second.weight},
                  {"episode_success", fb != feedback.end() && fb->second.has_outcome ? json(fb->second.success) : json(nullptr)}};
      const std::string image_path = o.out_dir + "/" + f.image;
      std::ofstream img(image_path, std::ios::binary | std::ios::trunc);
      img.write(reinterpret_cast<const char*>(f.jpeg.data()), static_cast<std::streamsize>(f.jpeg.size()));
      if (!img) {
        *error = image_path + ": cannot write";
        return false;
      }
      out << row.dump() << "\n";
      ++n->rows;
    }
  }
  out.close();
  if (!out) {
    *error = path + ": cannot write";
    return false;
  }
  return true;
}

}  // namespace mnemo::tools
