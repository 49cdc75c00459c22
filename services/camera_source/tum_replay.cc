#include "tum_replay.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include <fstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/text_file.h"

namespace mnemo::camera_source {
namespace {

// Lines quoted in errors are cut: a list may be any file.
std::string Clip(const std::string& s) { return s.size() <= 80 ? s : s.substr(0, 80) + "..."; }

struct Stamped {
  double t;
  std::string file;
};

bool ReadList(const std::string& path, std::vector<Stamped>* out, std::string* error) {
  return ForEachDataLine(path, [&](const std::string& line, std::string* why) {
    std::istringstream ss(line);
    Stamped s{0, ""};
    if (!(ss >> s.t >> s.file) || !std::isfinite(s.t)) {
      *why = "expected 'timestamp filename', got '" + Clip(line) + "'";
      return false;
    }
    // A list names images inside its own folder ("rgb/1305031102.175304.png"): an absolute path
    // or a ".." component would make a replay read files it was never given.
    if (s.file[0] == '/' || ("/" + s.file + "/").find("/../") != std::string::npos) {
      *why = "image path '" + Clip(s.file) + "' leaves the sequence folder";
      return false;
    }
    out->push_back(s);
    return true;
  }, error);
}

template <class T>
const T* Nearest(const std::vector<T>& sorted, double t, double max_dt) {
  auto it = std::lower_bound(sorted.begin(), sorted.end(), t, [](const T& a, double v) { return a.t < v; });
  const T* best = nullptr;
  double best_dt = max_dt;
  for (auto c : {it, it == sorted.begin() ? it : it - 1}) {
    if (c == sorted.end()) continue;
    const double dt = std::abs(c->t - t);
    if (dt <= best_dt) {
      best_dt = dt;
      best = &*c;
    }
  }
  return best;
}

}  // namespace

bool LoadTumSequence(const std::string& folder, double max_dt_s, TumSequence* out, std::string* error) {
  std::vector<Stamped> rgb, depth;
  if (!ReadList(folder + "/rgb.txt", &rgb, error) || !ReadList(folder + "/depth.txt", &depth, error)) return false;
  struct Pose {
    double t;
    Eigen::Isometry3d pose;
  };
  std::vector<Pose> poses;
  const bool ok = ForEachDataLine(folder + "/groundtruth.txt", [&](const std::string& line, std::string* why) {
    // strtod, not operator>>: it reads "nan" and "inf", which must be reported as such.
    std::istringstream ss(line);
    std::string tok;
    double v[8];
    int got = 0;
    bool numeric = true;
    while (got < 8 && ss >> tok) {
      char* end = nullptr;
      v[got++] = std::strtod(tok.c_str(), &end);
      numeric = numeric && end && *end == 0;
    }
    if (got != 8 || !numeric) {
      *why = "expected 'timestamp tx ty tz qx qy qz qw'";
      return false;
    }
    if (!std::all_of(std::begin(v), std::end(v), [](double x) { return std::isfinite(x); })) {
      *why = "non-finite value in pose";
      return false;
    }
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > 1e-3) {
      *why = "quaternion is not unit (norm " + std::to_string(q.norm()) + ")";
      return false;
    }
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.linear() = q.normalized().toRotationMatrix();
    p.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    poses.push_back({v[0], p});
    return true;
  }, error);
  if (!ok) return false;
  auto by_t = [](const auto& a, const auto& b) { return a.t < b.t; };
  std::sort(depth.begin(), depth.end(), by_t);
  std::sort(poses.begin(), poses.end(), by_t);
  out->entries.clear();
  for (const auto& c : rgb) {
    const Stamped* d = Nearest(depth, c.t, max_dt_s);
    const Pose* p = Nearest(poses, c.t, max_dt_s);
    if (!d || !p) continue;
    out->entries.push_back({c.t, folder + "/" + c.file, folder + "/" + d->file, p->pose});
  }
  if (out->entries.empty()) {
    *error = folder + ": no colour frame has a depth image and a pose within " + std::to_string(max_dt_s) + " s";
    return false;
  }
  out->camera.reset();
  const std::string camera_file = folder + "/camera.json";
  std::ifstream in(camera_file);
  if (!in) return true;
  const auto j = nlohmann::json::parse(in, nullptr, false);
  TumCamera c;
  auto number = [&](const char* key, double* v) {
    if (!j.is_object() || !j.contains(key) || !j[key].is_number() || !std::isfinite(j[key].get<double>()) || j[key].get<double>() <= 0) {
      *error = camera_file + ": needs a positive number \"" + key + "\"";
      return false;
    }
    *v = j[key].get<double>();
    return true;
  };
  if (!number("fx", &c.fx) || !number("fy", &c.fy) || !number("cx", &c.cx) || !number("cy", &c.cy) ||
      !number("depth_units_per_m", &c.depth_units_per_m)) {
    return false;
  }
  out->camera = c;
  return true;
}

bool LoadTumImages(const TumEntry& e, TumImages* out, std::string* error) {
  cv::Mat bgr, depth;
  try {
    bgr = cv::imread(e.rgb_path, cv::IMREAD_UNCHANGED);
    depth = cv::imread(e.depth_path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& ex) {
    *error = std::string("OpenCV: ") + ex.what();
    return false;
  }
  if (bgr.empty() || bgr.type() != CV_8UC3) {
    *error = e.rgb_path + ": not a readable 8-bit 3-channel image";
    return false;
  }
  if (depth.empty() || depth.type() != CV_16UC1) {
    *error = e.depth_path + ": not a readable 16-bit 1-channel depth image";
    return false;
  }
  if (bgr.size() != depth.size() || bgr.cols > 640 || bgr.rows > 480) {
    *error = e.rgb_path + ": colour and depth sizes differ or exceed 640x480";
    return false;
  }
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  out->width = rgb.cols;
  out->height = rgb.rows;
  out->rgb.assign(rgb.data, rgb.data + rgb.total() * 3);
  out->depth.assign(reinterpret_cast<const uint16_t*>(depth.data), reinterpret_cast<const uint16_t*>(depth.data) + depth.total());
  return true;
}

}  // namespace mnemo::camera_source
