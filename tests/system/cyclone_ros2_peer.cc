// A ROS 2 node as another DDS sees it: Eclipse Cyclone DDS 0.10 (what rmw_cyclonedds runs on) with
// ROS 2's topic names, type names and message layouts, its types made by Cyclone's idlc from the
// rmw IDL in idl/ros2/idl and from `mnemo ros2 msgs --dds-idl` (tests/CMakeLists.txt). Two roles:
//
//   cyclone_ros2_peer DOMAIN read SECONDS
//     Reads every mirror topic of a stack in ROS 2 mode, and rt/mnemo/health in mnemo_msgs's
//     layout, until camera_source and memory said they stop (their last health, SERVICE_STOPPING,
//     which carries their final counters) and it has every reliable mirror sample those counters
//     say was written (10 s more at most), or SECONDS passed; checks each sample it takes; lists
//     every endpoint discovery showed (topic, type, USER_DATA). Prints "cyclone-ready" once its
//     readers exist, then one JSON summary line:
//       {"topics": {"/tf": {"received": N, "valid": N, "invalid": [...]}, ...},
//        "health": {"<service>": {"<counter>": value}}, "self": "<its participant>",
//        "endpoints": [{"topic", "type", "user_data", "writer", "participant"}]}
//
//   cyclone_ros2_peer DOMAIN camera FOLDER RATE_HZ PASSES [NAMESPACE]
//     Plays an RGB-D sequence in the TUM layout (rgb.txt, depth.txt, groundtruth.txt: optical frame
//     poses; camera.json: intrinsics and depth units) as a ROS 2 RGB-D driver does, under NAMESPACE
//     (default /camera; realsense2_camera 4.x's launch file gives /camera/camera): sensor_msgs/Image
//     rgb8 on <ns>/color/image_raw, 16UC1 millimetres on <ns>/aligned_depth_to_color/image_raw,
//     CameraInfo on <ns>/color/camera_info, map -> camera_link on rt/tf before each frame and
//     camera_link -> camera_color_optical_frame once on rt/tf_static (transient local). Images are
//     stamped with the wall clock when written. Waits until camera_source's readers matched
//     ("cyclone-matched"), then writes at RATE_HZ, the first frame acknowledged by every reader
//     before the second is sent; prints "frame K STAMP_NS" per frame and
//     "published N" at the end. Writers reliable, keep last 5 (a RealSense's images are reliable).
//
// Exit 0 on success, 1 on a DDS or input failure, 2 on bad arguments.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <dds/dds.h>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "diagnostic_msgs/msg/DiagnosticArray.h"
#include "mnemo_msgs/msg/Health.h"
#include "sensor_msgs/msg/CameraInfo.h"
#include "sensor_msgs/msg/Image.h"
#include "tf2_msgs/msg/TFMessage.h"
#include "vision_msgs/msg/Detection2DArray.h"
#include "visualization_msgs/msg/MarkerArray.h"

namespace {

using nlohmann::json;

std::string Str(const char* s) { return s ? s : ""; }

// --- read ----------------------------------------------------------------------------------------

struct Stats {
  int received = 0, valid = 0;
  std::vector<std::string> invalid;  // the first few reasons
  void Check(const std::string& why) {
    ++received;
    if (why.empty()) {
      ++valid;
    } else if (invalid.size() < 5) {
      invalid.push_back(why);
    }
  }
};

std::string CheckImage(const sensor_msgs_msg_dds__Image_& m) {
  const std::string enc = Str(m.encoding);
  const uint32_t bpp = enc == "rgb8" ? 3 : enc == "16UC1" ? 2 : 0;
  if (!bpp) return "encoding " + enc;
  if (m.width == 0 || m.height == 0 || m.step != m.width * bpp) return "size or step";
  if (m.data._length != m.step * m.height) return "data length " + std::to_string(m.data._length);
  if (Str(m.header.frame_id).empty() || m.header.stamp.sec <= 0) return "header";
  return "";
}

std::string CheckInfo(const sensor_msgs_msg_dds__CameraInfo_& m) {
  if (m.width == 0 || m.height == 0 || !(m.k[0] > 0) || !(m.k[4] > 0) || m.k[8] != 1) return "K or size";
  if (Str(m.distortion_model) != "plumb_bob" || m.d._length != 5) return "distortion";
  return "";
}

std::string CheckTf(const tf2_msgs_msg_dds__TFMessage_& m) {
  if (m.transforms._length == 0) return "no transform";
  for (uint32_t i = 0; i < m.transforms._length; ++i) {
    const auto& t = m.transforms._buffer[i];
    const auto& q = t.transform.rotation;
    if (Str(t.header.frame_id).empty() || Str(t.child_frame_id).empty()) return "frame ids";
    if (std::fabs(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w - 1) > 1e-6) return "quaternion not unit";
    if (!std::isfinite(t.transform.translation.x + t.transform.translation.y + t.transform.translation.z)) return "translation";
  }
  return "";
}

std::string CheckDetections(const vision_msgs_msg_dds__Detection2DArray_& m) {
  for (uint32_t i = 0; i < m.detections._length; ++i) {
    const auto& d = m.detections._buffer[i];
    if (d.results._length != 1 || Str(d.results._buffer[0].hypothesis.class_id).empty()) return "hypothesis";
    const double s = d.results._buffer[0].hypothesis.score;
    if (!(s >= 0 && s <= 1)) return "score";
    if (!(d.bbox.size_x > 0 && d.bbox.size_y > 0)) return "box";
  }
  return Str(m.header.frame_id).empty() ? "header" : "";
}

std::string CheckMarkers(const visualization_msgs_msg_dds__MarkerArray_& m) {
  if (m.markers._length < 2 || m.markers._buffer[0].action != 3) return "no DELETEALL first";
  for (uint32_t i = 2; i < m.markers._length; ++i) {
    const auto& k = m.markers._buffer[i];
    if (Str(k.header.frame_id) != "map") return "frame " + Str(k.header.frame_id);
    if (k.type != 1 && k.type != 2 && k.type != 9) return "type " + std::to_string(k.type);
    if (k.type == 9 && Str(k.text).empty()) return "text marker without text";
  }
  return "";
}

std::string CheckDiagnostics(const diagnostic_msgs_msg_dds__DiagnosticArray_& m) {
  if (m.status._length != 1) return "status count";
  const std::string name = Str(m.status._buffer[0].name);
  if (name.rfind("mnemo/", 0) != 0 || m.status._buffer[0].level > 3) return "status " + name;
  return "";
}

struct Topic {
  std::string ros_name;
  const dds_topic_descriptor_t* desc;
  bool best_effort;
  dds_entity_t reader = 0;
  Stats stats;
};

// Every endpoint discovery showed, from Cyclone's built-in topics.
void TakeEndpoints(dds_entity_t reader, bool writer, std::map<std::string, json>* out) {
  void* samples[16] = {nullptr};
  dds_sample_info_t infos[16];
  dds_return_t n;
  while ((n = dds_take(reader, samples, infos, 16, 16)) > 0) {
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      const auto* e = static_cast<const dds_builtintopic_endpoint_t*>(samples[i]);
      void* ud = nullptr;
      size_t size = 0;
      std::string user_data;
      if (e->qos && dds_qget_userdata(e->qos, &ud, &size) && ud) {
        user_data.assign(static_cast<const char*>(ud), size);
        dds_free(ud);
      }
      char key[64];
      std::snprintf(key, sizeof key, "%d:", writer ? 1 : 0);
      std::string id(key), participant;
      for (unsigned char b : e->key.v) id += "0123456789abcdef"[b >> 4], id += "0123456789abcdef"[b & 15];
      for (unsigned char b : e->participant_key.v) participant += "0123456789abcdef"[b >> 4], participant += "0123456789abcdef"[b & 15];
      (*out)[id] = {{"topic", Str(e->topic_name)}, {"type", Str(e->type_name)}, {"user_data", user_data}, {"writer", writer},
                    {"participant", participant}};
    }
    dds_return_loan(reader, samples, n);
  }
}

int Read(dds_domainid_t domain, int seconds) {
  dds_entity_t pp = dds_create_participant(domain, nullptr, nullptr);
  if (pp < 0) {
    std::fprintf(stderr, "cyclone_ros2_peer: dds_create_participant: %s\n", dds_strretcode(-pp));
    return 1;
  }
  std::vector<Topic> topics = {
      {"/mnemo/camera/color/image_raw", &sensor_msgs_msg_dds__Image__desc, true},
      {"/mnemo/camera/aligned_depth_to_color/image_raw", &sensor_msgs_msg_dds__Image__desc, true},
      {"/mnemo/camera/color/camera_info", &sensor_msgs_msg_dds__CameraInfo__desc, true},
      {"/mnemo/camera/aligned_depth_to_color/camera_info", &sensor_msgs_msg_dds__CameraInfo__desc, true},
      {"/tf", &tf2_msgs_msg_dds__TFMessage__desc, false},
      {"/tf_static", &tf2_msgs_msg_dds__TFMessage__desc, false},
      {"/mnemo/perception/detections_2d", &vision_msgs_msg_dds__Detection2DArray__desc, false},
      {"/mnemo/memory/markers", &visualization_msgs_msg_dds__MarkerArray__desc, false},
      {"/diagnostics", &diagnostic_msgs_msg_dds__DiagnosticArray__desc, false},
      {"/mnemo/health", &mnemo_msgs_msg_dds__Health__desc, false},
  };
  dds_entity_t ws = dds_create_waitset(pp);
  for (auto& t : topics) {
    const std::string dds_name = "rt" + t.ros_name;
    dds_entity_t topic = dds_create_topic(pp, t.desc, dds_name.c_str(), nullptr, nullptr);
    if (topic < 0) {
      std::fprintf(stderr, "cyclone_ros2_peer: topic %s: %s\n", dds_name.c_str(), dds_strretcode(-topic));
      return 1;
    }
    dds_qos_t* qos = dds_create_qos();
    // As ROS 2 subscribers ask: sensor data best effort, tf as tf2_ros's listener (/tf_static
    // transient local), markers, detections, diagnostics and health rclcpp's default, reliable.
    dds_qset_reliability(qos, t.best_effort ? DDS_RELIABILITY_BEST_EFFORT : DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, t.best_effort ? 5 : 100);
    if (t.ros_name == "/tf_static" || t.ros_name == "/mnemo/health" || t.ros_name == "/mnemo/memory/markers") {
      dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
    }
    t.reader = dds_create_reader(pp, topic, qos, nullptr);
    dds_delete_qos(qos);
    if (t.reader < 0) {
      std::fprintf(stderr, "cyclone_ros2_peer: reader %s: %s\n", dds_name.c_str(), dds_strretcode(-t.reader));
      return 1;
    }
    dds_waitset_attach(ws, dds_create_readcondition(t.reader, DDS_ANY_STATE), t.reader);
  }
  const dds_entity_t pubs = dds_create_reader(pp, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr);
  const dds_entity_t subs = dds_create_reader(pp, DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, nullptr);
  std::printf("cyclone-ready\n");
  std::fflush(stdout);
  std::map<std::string, std::map<std::string, int64_t>> health;
  std::map<std::string, json> endpoints;
  std::set<std::string> stopped;  // services whose SERVICE_STOPPING health came
  int rounds_after_stop = 0;
  auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  // The reliable mirrors' samples written, by the producers' final counters: once both stopped,
  // the node reads on until it has them all (another topic's samples may still be on their way),
  // 10 s at most.
  auto have_all = [&] {
    for (const auto& t : topics) {
      if (t.best_effort || t.ros_name == "/diagnostics" || t.ros_name == "/mnemo/health") continue;
      const std::string counter = "ros2/" + t.ros_name;
      for (const char* service : {"camera_source", "memory"}) {
        const auto it = health[service].find(counter);
        if (it != health[service].end() && t.stats.received < it->second) return false;
      }
    }
    return true;
  };
  while (std::chrono::steady_clock::now() < deadline) {
    if (stopped.count("camera_source") && stopped.count("memory")) {
      if (rounds_after_stop++ == 0) deadline = std::min(deadline, std::chrono::steady_clock::now() + std::chrono::seconds(10));
      if (rounds_after_stop > 2 && have_all()) break;  // a round or two more takes what was queued
    }
    TakeEndpoints(pubs, true, &endpoints);
    TakeEndpoints(subs, false, &endpoints);
    if (dds_waitset_wait(ws, nullptr, 0, DDS_MSECS(100)) <= 0 && rounds_after_stop == 0) continue;
    for (auto& t : topics) {
      void* samples[8] = {nullptr};
      dds_sample_info_t infos[8];
      const dds_return_t n = dds_take(t.reader, samples, infos, 8, 8);
      for (dds_return_t i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        const void* s = samples[i];
        if (t.desc == &sensor_msgs_msg_dds__Image__desc) {
          t.stats.Check(CheckImage(*static_cast<const sensor_msgs_msg_dds__Image_*>(s)));
        } else if (t.desc == &sensor_msgs_msg_dds__CameraInfo__desc) {
          t.stats.Check(CheckInfo(*static_cast<const sensor_msgs_msg_dds__CameraInfo_*>(s)));
        } else if (t.desc == &tf2_msgs_msg_dds__TFMessage__desc) {
          t.stats.Check(CheckTf(*static_cast<const tf2_msgs_msg_dds__TFMessage_*>(s)));
        } else if (t.desc == &vision_msgs_msg_dds__Detection2DArray__desc) {
          t.stats.Check(CheckDetections(*static_cast<const vision_msgs_msg_dds__Detection2DArray_*>(s)));
        } else if (t.desc == &visualization_msgs_msg_dds__MarkerArray__desc) {
          t.stats.Check(CheckMarkers(*static_cast<const visualization_msgs_msg_dds__MarkerArray_*>(s)));
        } else if (t.desc == &diagnostic_msgs_msg_dds__DiagnosticArray__desc) {
          t.stats.Check(CheckDiagnostics(*static_cast<const diagnostic_msgs_msg_dds__DiagnosticArray_*>(s)));
        } else {
          const auto& h = *static_cast<const mnemo_msgs_msg_dds__Health_*>(s);
          t.stats.Check(Str(h.service).empty() || h.state > 3 ? "service or state" : "");
          if (h.state == 3) stopped.insert(Str(h.service));  // SERVICE_STOPPING: its last sample
          auto& counters = health[Str(h.service)];
          for (uint32_t k = 0; k < h.counters._length; ++k) {
            counters[Str(h.counters._buffer[k].name)] = h.counters._buffer[k].value;
          }
        }
      }
      if (n > 0) dds_return_loan(t.reader, samples, n);
    }
  }
  TakeEndpoints(pubs, true, &endpoints);
  TakeEndpoints(subs, false, &endpoints);
  dds_guid_t self;
  dds_get_guid(pp, &self);
  std::string self_hex;
  for (unsigned char b : self.v) self_hex += "0123456789abcdef"[b >> 4], self_hex += "0123456789abcdef"[b & 15];
  json out = {{"topics", json::object()}, {"health", health}, {"endpoints", json::array()}, {"self", self_hex}};
  for (const auto& t : topics) {
    out["topics"][t.ros_name] = {{"received", t.stats.received}, {"valid", t.stats.valid}, {"invalid", t.stats.invalid}};
  }
  for (const auto& [id, e] : endpoints) out["endpoints"].push_back(e);
  std::printf("%s\n", out.dump().c_str());
  std::fflush(stdout);
  dds_delete(pp);
  return 0;
}

// --- camera --------------------------------------------------------------------------------------

struct Entry {
  std::string rgb, depth;
  Eigen::Isometry3d world_T_optical = Eigen::Isometry3d::Identity();
};

// "timestamp value..." lines of a TUM list, '#' comments skipped, in file order.
std::vector<std::pair<double, std::string>> ReadList(const std::string& path) {
  std::vector<std::pair<double, std::string>> out;
  std::ifstream f(path);
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    double t;
    s >> t;
    std::string rest;
    std::getline(s, rest);
    out.emplace_back(t, rest.substr(rest.find_first_not_of(' ')));
  }
  return out;
}

bool LoadSequence(const std::string& dir, std::vector<Entry>* out, json* camera) {
  std::ifstream cj(dir + "/camera.json");
  if (!cj) return false;
  cj >> *camera;
  const auto rgb = ReadList(dir + "/rgb.txt"), depth = ReadList(dir + "/depth.txt"), gt = ReadList(dir + "/groundtruth.txt");
  if (rgb.empty() || rgb.size() != depth.size() || rgb.size() != gt.size()) return false;
  for (size_t i = 0; i < rgb.size(); ++i) {
    Entry e;
    e.rgb = dir + "/" + rgb[i].second;
    e.depth = dir + "/" + depth[i].second;
    std::istringstream p(gt[i].second);
    double tx, ty, tz, qx, qy, qz, qw;
    p >> tx >> ty >> tz >> qx >> qy >> qz >> qw;
    e.world_T_optical.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
    e.world_T_optical.translation() = Eigen::Vector3d(tx, ty, tz);
    out->push_back(e);
  }
  return true;
}

builtin_interfaces_msg_dds__Time_ Now(int64_t* ns) {
  *ns = std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  builtin_interfaces_msg_dds__Time_ t;
  t.sec = static_cast<int32_t>(*ns / 1000000000);
  t.nanosec = static_cast<uint32_t>(*ns % 1000000000);
  return t;
}

geometry_msgs_msg_dds__TransformStamped_ Transform(const char* parent, const char* child, builtin_interfaces_msg_dds__Time_ stamp,
                                                   const Eigen::Isometry3d& t) {
  geometry_msgs_msg_dds__TransformStamped_ x{};
  x.header.stamp = stamp;
  x.header.frame_id = const_cast<char*>(parent);
  x.child_frame_id = const_cast<char*>(child);
  const Eigen::Quaterniond q(t.rotation());
  x.transform.translation = {t.translation().x(), t.translation().y(), t.translation().z()};
  x.transform.rotation = {q.x(), q.y(), q.z(), q.w()};
  return x;
}

dds_entity_t Writer(dds_entity_t pp, const dds_topic_descriptor_t* desc, const char* name, bool transient_local) {
  dds_entity_t topic = dds_create_topic(pp, desc, name, nullptr, nullptr);
  if (topic < 0) return topic;
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, transient_local ? 1 : 5);
  if (transient_local) dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_entity_t w = dds_create_writer(pp, topic, qos, nullptr);
  dds_delete_qos(qos);
  return w;
}

int Camera(dds_domainid_t domain, const std::string& dir, double rate_hz, int passes, const std::string& name_space) {
  std::vector<Entry> seq;
  json camera;
  if (!LoadSequence(dir, &seq, &camera)) {
    std::fprintf(stderr, "cyclone_ros2_peer: cannot read the TUM folder %s\n", dir.c_str());
    return 1;
  }
  dds_entity_t pp = dds_create_participant(domain, nullptr, nullptr);
  if (pp < 0) return 1;
  const std::string rt = "rt" + name_space;
  const dds_entity_t color = Writer(pp, &sensor_msgs_msg_dds__Image__desc, (rt + "/color/image_raw").c_str(), false);
  const dds_entity_t depth =
      Writer(pp, &sensor_msgs_msg_dds__Image__desc, (rt + "/aligned_depth_to_color/image_raw").c_str(), false);
  const dds_entity_t info = Writer(pp, &sensor_msgs_msg_dds__CameraInfo__desc, (rt + "/color/camera_info").c_str(), false);
  const dds_entity_t tf = Writer(pp, &tf2_msgs_msg_dds__TFMessage__desc, "rt/tf", false);
  const dds_entity_t tf_static = Writer(pp, &tf2_msgs_msg_dds__TFMessage__desc, "rt/tf_static", true);
  for (dds_entity_t w : {color, depth, info, tf, tf_static}) {
    if (w < 0) {
      std::fprintf(stderr, "cyclone_ros2_peer: a writer: %s\n", dds_strretcode(-w));
      return 1;
    }
  }
  // link -> optical (x right, y down, z forward), as a RealSense driver latches it.
  Eigen::Isometry3d link_T_optical = Eigen::Isometry3d::Identity();
  link_T_optical.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  int64_t ns = 0;
  auto st = Transform("camera_link", "camera_color_optical_frame", Now(&ns), link_T_optical);
  tf2_msgs_msg_dds__TFMessage_ statics{};
  statics.transforms._length = statics.transforms._maximum = 1;
  statics.transforms._buffer = &st;
  dds_write(tf_static, &statics);
  // Until camera_source's readers of the images, camera info and tf matched: a waitset on each
  // writer's publication-matched status, 30 s at most.
  {
    dds_entity_t ws = dds_create_waitset(pp);
    for (dds_entity_t w : {color, depth, info, tf}) {
      dds_set_status_mask(w, DDS_PUBLICATION_MATCHED_STATUS);
      dds_waitset_attach(ws, w, w);
    }
    const dds_time_t until = dds_time() + DDS_SECS(30);
    auto all_matched = [&] {
      for (dds_entity_t w : {color, depth, info, tf}) {
        dds_publication_matched_status_t m;
        if (dds_get_publication_matched_status(w, &m) != DDS_RETCODE_OK || m.current_count == 0) return false;
      }
      return true;
    };
    while (!all_matched() && dds_time() < until) dds_waitset_wait_until(ws, nullptr, 0, until);
    if (!all_matched()) {
      std::fprintf(stderr, "cyclone_ros2_peer: camera_source's readers did not match within 30 s\n");
      return 1;
    }
  }
  std::printf("cyclone-matched\n");
  std::fflush(stdout);
  const int width = camera["width"], height = camera["height"];
  const double units = camera["depth_units_per_m"];
  sensor_msgs_msg_dds__CameraInfo_ ci{};
  ci.header.frame_id = const_cast<char*>("camera_color_optical_frame");
  ci.width = width;
  ci.height = height;
  ci.distortion_model = const_cast<char*>("plumb_bob");
  double d[5] = {0, 0, 0, 0, 0};
  ci.d._length = ci.d._maximum = 5;
  ci.d._buffer = d;
  const double fx = camera["fx"], fy = camera["fy"], cx = camera["cx"], cy = camera["cy"];
  const double k[9] = {fx, 0, cx, 0, fy, cy, 0, 0, 1}, r[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const double p[12] = {fx, 0, cx, 0, 0, fy, cy, 0, 0, 0, 1, 0};
  std::memcpy(ci.k, k, sizeof k);
  std::memcpy(ci.r, r, sizeof r);
  std::memcpy(ci.p, p, sizeof p);
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(1.0 / rate_hz));
  auto next = std::chrono::steady_clock::now();
  int published = 0;
  std::vector<uint8_t> rgb_bytes, depth_bytes;
  for (int pass = 0; pass < passes; ++pass) {
    for (const auto& e : seq) {
      const cv::Mat bgr = cv::imread(e.rgb, cv::IMREAD_COLOR);
      const cv::Mat dep = cv::imread(e.depth, cv::IMREAD_UNCHANGED);
      if (bgr.empty() || dep.empty() || dep.type() != CV_16UC1 || bgr.cols != width || dep.cols != width) {
        std::fprintf(stderr, "cyclone_ros2_peer: cannot use %s / %s\n", e.rgb.c_str(), e.depth.c_str());
        return 1;
      }
      rgb_bytes.resize(static_cast<size_t>(width) * height * 3);
      for (int v = 0; v < height; ++v) {
        const uint8_t* row = bgr.ptr<uint8_t>(v);
        for (int u = 0; u < width; ++u) {
          uint8_t* px = &rgb_bytes[(static_cast<size_t>(v) * width + u) * 3];
          px[0] = row[3 * u + 2];
          px[1] = row[3 * u + 1];
          px[2] = row[3 * u];
        }
      }
      depth_bytes.resize(static_cast<size_t>(width) * height * 2);
      for (int v = 0; v < height; ++v) {
        const uint16_t* row = dep.ptr<uint16_t>(v);
        for (int u = 0; u < width; ++u) {
          const uint16_t mm = static_cast<uint16_t>(std::lround(row[u] * 1000.0 / units));
          std::memcpy(&depth_bytes[(static_cast<size_t>(v) * width + u) * 2], &mm, 2);
        }
      }
      std::this_thread::sleep_until(next);  // a camera's frame clock
      next += period;
      const auto stamp = Now(&ns);
      auto moving = Transform("map", "camera_link", stamp, e.world_T_optical * link_T_optical.inverse());
      tf2_msgs_msg_dds__TFMessage_ tfm{};
      tfm.transforms._length = tfm.transforms._maximum = 1;
      tfm.transforms._buffer = &moving;
      dds_write(tf, &tfm);
      ci.header.stamp = stamp;
      dds_write(info, &ci);
      sensor_msgs_msg_dds__Image_ img{};
      img.header.stamp = stamp;
      img.header.frame_id = const_cast<char*>("camera_color_optical_frame");
      img.width = width;
      img.height = height;
      img.encoding = const_cast<char*>("rgb8");
      img.step = width * 3;
      img.data._length = img.data._maximum = static_cast<uint32_t>(rgb_bytes.size());
      img.data._buffer = rgb_bytes.data();
      dds_write(color, &img);
      img.encoding = const_cast<char*>("16UC1");
      img.step = width * 2;
      img.data._length = img.data._maximum = static_cast<uint32_t>(depth_bytes.size());
      img.data._buffer = depth_bytes.data();
      dds_write(depth, &img);
      std::printf("frame %d %lld\n", published++, static_cast<long long>(ns));
      std::fflush(stdout);
      // Matched on this side is not matched on camera_source's: a reader that learns of a writer
      // late drops what came before and asks for it again, which a writer keeping 5 frames can
      // give only for 5 frame periods (seen under a loaded suite: frame 0's colour image lost,
      // its depth rejected unpaired). So the first frame is acknowledged by every reader before
      // the next is sent.
      if (published == 1) {
        for (dds_entity_t w : {color, depth, info, tf}) {
          if (dds_wait_for_acks(w, DDS_SECS(30)) != DDS_RETCODE_OK) {
            std::fprintf(stderr, "cyclone_ros2_peer: the first frame was not acknowledged within 30 s\n");
            return 1;
          }
        }
        next = std::chrono::steady_clock::now() + period;
      }
    }
  }
  // Reliable writers: give every sample its acknowledgment before the participant goes.
  for (dds_entity_t w : {color, depth, info, tf}) dds_wait_for_acks(w, DDS_SECS(10));
  std::printf("published %d\n", published);
  std::fflush(stdout);
  dds_delete(pp);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 4 && std::string(argv[2]) == "read") return Read(std::atoi(argv[1]), std::atoi(argv[3]));
  if (argc >= 6 && std::string(argv[2]) == "camera") {
    return Camera(std::atoi(argv[1]), argv[3], std::atof(argv[4]), std::atoi(argv[5]), argc >= 7 ? argv[6] : "/camera");
  }
  std::fprintf(stderr, "usage: cyclone_ros2_peer DOMAIN read SECONDS | DOMAIN camera FOLDER RATE_HZ PASSES [NAMESPACE]\n");
  return 2;
}
