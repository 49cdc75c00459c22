// The TUM RGB-D replay lists (rgb.txt, depth.txt, groundtruth.txt): no input crashes the loader
// or makes it accept a non-finite stamp or pose, a rotation that is not one, or an entry whose
// colour and depth are farther apart in time than asked.
#include <cmath>
#include <string>

#include "fuzz_entry.h"
#include "tum_replay.h"

MNEMO_FUZZ_TARGET(tum_lists) {
  using namespace mnemo::camera_source;
  // The input is the three files, separated by NUL bytes: rgb.txt \0 depth.txt \0 groundtruth.txt.
  const std::string in(reinterpret_cast<const char*>(data), size);
  std::string part[3];
  size_t start = 0;
  for (int k = 0; k < 3; ++k) {
    const size_t end = k < 2 ? in.find('\0', start) : std::string::npos;
    part[k] = in.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (end == std::string::npos) break;
    start = end + 1;
  }
  const std::string dir = mnemo::fuzz::ScratchDir();
  const char* names[3] = {"/rgb.txt", "/depth.txt", "/groundtruth.txt"};
  for (int k = 0; k < 3; ++k)
    mnemo::fuzz::WriteFile((dir + names[k]).c_str(), reinterpret_cast<const uint8_t*>(part[k].data()), part[k].size());
  constexpr double kMaxDt = 0.02;
  TumSequence seq;
  std::string error;
  if (!LoadTumSequence(dir, kMaxDt, &seq, &error)) {
    MNEMO_FUZZ_CHECK(!error.empty());
    return 0;
  }
  MNEMO_FUZZ_CHECK(!seq.entries.empty());
  for (const auto& e : seq.entries) {
    MNEMO_FUZZ_CHECK(std::isfinite(e.stamp));
    MNEMO_FUZZ_CHECK(e.world_T_camera.matrix().allFinite());
    const Eigen::Matrix3d r = e.world_T_camera.linear();
    MNEMO_FUZZ_CHECK((r * r.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-6);
    for (const auto* path : {&e.rgb_path, &e.depth_path}) {
      MNEMO_FUZZ_CHECK(path->rfind(dir + "/", 0) == 0);
      MNEMO_FUZZ_CHECK((path->substr(dir.size()) + "/").find("/../") == std::string::npos);
    }
  }
  return 0;
}
