#include "tum_replay.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace mnemo::camera_source {
namespace {

struct Stamped {
  double t;
  std::string file;
  int line;
};

bool ReadList(const std::string& path, std::vector<Stamped>* out, std::string* error) {
  std::ifstream in(path);
  if (!in) {
    *error = path + ": cannot open";
    return false;
  }
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    Stamped s{0, "", n};
    if (!(ss >> s.t >> s.file) || !std::isfinite(s.t)) {
      *error = path + ":" + std::to_string(n) + ": expected 'timestamp filename', got '" + line + "'";
      return false;
    }
    out->push_back(s);
  }
  return true;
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
  const std::string gt_path = folder + "/groundtruth.txt";
  std::ifstream in(gt_path);
  if (!in) {
    *error = gt_path + ": cannot open";
    return false;
  }
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line[0] == '#') continue;
    // strtod, not operator>>: it reads "nan" and "inf", which must be reported as such.
    std::istringstream ss(line);
    std::string tok;
    double vals[8];
    int got = 0;
    bool numeric = true;
    while (got < 8 && ss >> tok) {
      char* end = nullptr;
      vals[got++] = std::strtod(tok.c_str(), &end);
      numeric = numeric && end && *end == 0;
    }
    if (got != 8 || !numeric) {
      *error = gt_path + ":" + std::to_string(n) + ": expected 'timestamp tx ty tz qx qy qz qw'";
      return false;
    }
    const double t = vals[0], tx = vals[1], ty = vals[2], tz = vals[3], qx = vals[4], qy = vals[5], qz = vals[6],
                 qw = vals[7];
    if (!std::all_of(std::begin(vals), std::end(vals), [](double v) { return std::isfinite(v); })) {
      *error = gt_path + ":" + std::to_string(n) + ": non-finite value in pose";
      return false;
    }
    Eigen::Quaterniond q(qw, qx, qy, qz);
    if (std::abs(q.norm() - 1.0) > 1e-3) {
      *error = gt_path + ":" + std::to_string(n) + ": quaternion is not unit (norm " + std::to_string(q.norm()) + ")";
      return false;
    }
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.linear() = q.normalized().toRotationMatrix();
    p.translation() = Eigen::Vector3d(tx, ty, tz);
    poses.push_back({t, p});
  }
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
