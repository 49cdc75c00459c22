#include "world/detector.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace mnemo::world {
namespace {

// A uniform number in [0, 1) that is a pure function of its inputs: the same instance seen
// from the same viewpoint cell gets the same fault every time.
double Hash01(uint64_t a, uint64_t b = 0, uint64_t c = 0, uint64_t d = 0) {
  Rng r(a * 0x9e3779b97f4a7c15ull ^ (b + 0x632be59bd9b4e019ull) * 0xbf58476d1ce4e5b9ull ^
        (c + 0x8cb92ba72f3d8dd7ull) * 0x94d049bb133111ebull ^ (d + 0x1234567ull) * 0xd6e8feb86659fd93ull);
  return r.Uniform();
}

// Salts, one per kind of decision.
enum Salt : uint64_t { kMiss = 1, kConfusability, kConfused, kAltLabel, kBleeds, kBleedPx, kFragment, kMerge,
                       kPhantomFurniture, kPhantomX, kPhantomY, kPhantomLabel, kPhantomSeen, kCloseLook };

uint64_t ViewpointKey(const Eigen::Isometry3d& world_T_camera, const DetectorOptions& o) {
  const Eigen::Vector3d p = world_T_camera.translation();
  const Eigen::Vector3d z = world_T_camera.linear().col(2);  // optical axis
  const double yaw = std::atan2(z.y(), z.x()) * 180 / M_PI;
  const int64_t bx = static_cast<int64_t>(std::floor(p.x() / o.viewpoint_cell_m));
  const int64_t by = static_cast<int64_t>(std::floor(p.y() / o.viewpoint_cell_m));
  const int64_t byaw = static_cast<int64_t>(std::floor((yaw + 180) / o.viewpoint_yaw_deg));
  const int64_t bpitch = static_cast<int64_t>(std::floor(std::asin(std::clamp(-z.z(), -1.0, 1.0)) / 0.3));
  // Unsigned: the mixing wraps by design (signed overflow would be undefined).
  const auto u = [](int64_t v) { return static_cast<uint64_t>(v); };
  return ((u(bx) * 1315423911ull + u(by)) * 2654435761ull + u(byaw)) * 40503ull + u(bpitch);
}

struct Stats {
  int pixels = 0;
  int u_min = 1 << 30, v_min = 1 << 30, u_max = -1, v_max = -1;
  double depth_sum = 0;
  int depth_n = 0;
};

// Pixel area of a world box's projection (its 2D bounding box, clipped to the image); 0 when any
// corner is behind the camera.
double ProjectedArea(const Eigen::AlignedBox3d& box, const CameraModel& cam, const Eigen::Isometry3d& camera_T_world) {
  double u0 = 1e18, v0 = 1e18, u1 = -1e18, v1 = -1e18;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d c = camera_T_world * box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k));
    if (c.z() < 0.05) return 0;
    const double u = cam.fx * c.x() / c.z() + cam.cx, v = cam.fy * c.y() / c.z() + cam.cy;
    u0 = std::min(u0, u);
    u1 = std::max(u1, u);
    v0 = std::min(v0, v);
    v1 = std::max(v1, v);
  }
  u0 = std::max(u0, 0.0);
  v0 = std::max(v0, 0.0);
  u1 = std::min(u1, cam.width - 1.0);
  v1 = std::min(v1, cam.height - 1.0);
  return u1 > u0 && v1 > v0 ? (u1 - u0 + 1) * (v1 - v0 + 1) : 0;
}

}  // namespace

bool DetectorOptions::Preset(const std::string& name, DetectorOptions* out) {
  DetectorOptions o;
  if (name == "gt") {
    o.faults = false;
  } else if (name == "hard") {
    o.miss_near = 0.10;
    o.miss_far = 0.65;
    o.far_m = 3.5;
    o.small_miss = 0.65;
    o.occlusion_miss = 0.55;
    o.confusion = 0.20;
    o.bleed_share = 0.8;
    o.bleed_px = 5;
    o.fragment_rate = 0.5;
    o.merge_rate = 0.5;
    o.phantoms_per_room = 1.0;
    o.phantom_rate = 0.7;
    o.score_noise = 0.15;
  } else if (name != "faulty") {
    return false;
  }
  *out = o;
  return true;
}

const std::vector<std::string>& SimilarCategories(const std::string& type) {
  static const std::vector<std::vector<std::string>> kGroups = {
      {"Mug", "Cup"}, {"Fork", "Spoon", "ButterKnife", "Knife"}, {"Bowl", "Plate"}, {"Pen", "Pencil"},
      {"SaltShaker", "PepperShaker"}, {"Apple", "Tomato", "Potato"}, {"CellPhone", "RemoteControl"},
      {"SprayBottle", "SoapBottle"}, {"Pillow", "TeddyBear"}, {"Pot", "Pan"}, {"Book", "Newspaper"},
      {"Watch", "AlarmClock"}, {"Vase", "Statue"}, {"KeyChain", "CreditCard"}};
  static const std::map<std::string, std::vector<std::string>> kSimilar = [] {
    std::map<std::string, std::vector<std::string>> m;
    for (const auto& g : kGroups) {
      for (const auto& a : g) {
        for (const auto& b : g) {
          if (a != b) m[a].push_back(b);
        }
      }
    }
    return m;
  }();
  static const std::vector<std::string> kNone;
  auto it = kSimilar.find(type);
  return it == kSimilar.end() ? kNone : it->second;
}

std::string CloseLook(const World& world, int obj, const Eigen::Isometry3d& world_T_camera, const DetectorOptions& o) {
  if (obj < 0 || obj >= static_cast<int>(world.home().objects.size())) return "";
  const std::string& type = world.home().objects[obj].type;
  if (!o.faults) return type;
  const uint64_t look = ViewpointKey(world_T_camera, o) ^ (kCloseLook * 0x9e3779b97f4a7c15ull);
  if (Hash01(o.seed, obj, look, kMiss) < o.miss_near) return "";
  const auto& similar = SimilarCategories(type);
  const double p_confuse = 2 * o.confusion * Hash01(o.seed, obj, kConfusability);
  if (!similar.empty() && Hash01(o.seed, obj, look, kConfused) < p_confuse) {
    return similar[static_cast<size_t>(Hash01(o.seed, obj, kAltLabel) * similar.size())];
  }
  return type;
}

std::vector<PhantomSite> PhantomSites(const Home& home, const DetectorOptions& o) {
  std::vector<PhantomSite> out;
  if (!o.faults || home.furniture.empty() || home.objects.empty()) return out;
  const int n = static_cast<int>(std::lround(o.phantoms_per_room * home.rooms.size()));
  for (int k = 0; k < n; ++k) {
    const auto& f = home.furniture[static_cast<size_t>(Hash01(o.seed, k, kPhantomFurniture) * home.furniture.size())];
    if (f.mounted) continue;
    const Eigen::Vector3d lo = f.box.min(), hi = f.box.max();
    const double x = lo.x() + (0.15 + 0.7 * Hash01(o.seed, k, kPhantomX)) * (hi.x() - lo.x());
    const double y = lo.y() + (0.15 + 0.7 * Hash01(o.seed, k, kPhantomY)) * (hi.y() - lo.y());
    const auto& label = home.objects[static_cast<size_t>(Hash01(o.seed, k, kPhantomLabel) * home.objects.size())].type;
    out.push_back({Eigen::Vector3d(x, y, hi.z() + 0.02), label});
  }
  return out;
}

std::vector<int> VisibleObjects(const World& world, const InstanceIds& ids, const RenderedFrame& frame, int min_pixels) {
  std::vector<int> pixels(world.home().objects.size(), 0);
  for (uint16_t id : frame.instance) {
    const int obj = ids.ObjectOf(id);
    if (obj >= 0 && obj < static_cast<int>(pixels.size())) ++pixels[obj];
  }
  std::vector<int> out;
  for (size_t o = 0; o < pixels.size(); ++o) {
    if (pixels[o] >= min_pixels && static_cast<int>(o) != world.state().held) out.push_back(static_cast<int>(o));
  }
  return out;
}

std::vector<Detection> Detect(const World& world, const InstanceIds& ids, const RenderedFrame& frame,
                              const CameraModel& cam, const Eigen::Isometry3d& world_T_camera, const DetectorOptions& o,
                              Rng& rng, std::vector<uint16_t>* mask) {
  const int w = frame.width, h = frame.height;
  const Eigen::Isometry3d camera_T_world = world_T_camera.inverse();
  const uint64_t vp = ViewpointKey(world_T_camera, o);
  std::map<int, Stats> seen;  // object index -> pixels; std::map: deterministic order
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const int idx = v * w + u;
      const int obj = ids.ObjectOf(frame.instance[idx]);
      if (obj < 0) continue;
      auto& s = seen[obj];
      ++s.pixels;
      s.u_min = std::min(s.u_min, u);
      s.u_max = std::max(s.u_max, u);
      s.v_min = std::min(s.v_min, v);
      s.v_max = std::max(s.v_max, v);
      if (frame.depth_mm[idx] > 0) {
        s.depth_sum += frame.depth_mm[idx] * 0.001;
        ++s.depth_n;
      }
    }
  }
  mask->assign(static_cast<size_t>(w) * h, 0);
  std::vector<Detection> out;
  auto add_pixels = [&](Detection& d, int u, int v) {
    (*mask)[v * w + u] = d.mask_value;
    d.u_min = std::min(d.u_min, u);
    d.v_min = std::min(d.v_min, v);
    d.u_max = std::max(d.u_max, u);
    d.v_max = std::max(d.v_max, v);
  };
  int next_mask = 1;  // unique per detection made, merged or not (compacted at the end)
  auto fresh = [&](int obj, const std::string& label, float score) {
    Detection d;
    d.object = obj;
    d.label = label;
    d.score = score;
    d.u_min = w;
    d.v_min = h;
    d.u_max = -1;
    d.v_max = -1;
    d.mask_value = static_cast<uint16_t>(next_mask++);
    return d;
  };
  for (const auto& [obj, s] : seen) {
    if (s.pixels < o.min_pixels || obj == world.state().held) continue;  // the held object is not "seen"
    const std::string& type = world.home().objects[obj].type;
    if (!o.faults) {
      Detection d = fresh(obj, type, 1.0f);
      for (int v = s.v_min; v <= s.v_max; ++v) {
        for (int u = s.u_min; u <= s.u_max; ++u) {
          if (ids.ObjectOf(frame.instance[v * w + u]) == obj) add_pixels(d, u, v);
        }
      }
      out.push_back(d);
      continue;
    }
    const double dist = s.depth_n > 0 ? s.depth_sum / s.depth_n : o.far_m;
    const double t = std::clamp((dist - o.near_m) / (o.far_m - o.near_m), 0.0, 1.0);
    // Hidden share: visible pixels against the projection of the whole object (a box fills
    // about three quarters of its projected bounding box).
    const Eigen::Vector3d pos = world.ObjectPosition(obj), half = world.home().objects[obj].size / 2;
    const double area = ProjectedArea(Eigen::AlignedBox3d(pos - half, pos + half), cam, camera_T_world);
    const double occlusion = area > 0 ? std::clamp(1.0 - s.pixels / (0.75 * area), 0.0, 1.0) : 0.0;
    double p_miss = o.miss_near + (o.miss_far - o.miss_near) * t;
    if (std::max(s.u_max - s.u_min + 1, s.v_max - s.v_min + 1) < o.small_px) p_miss = std::max(p_miss, o.small_miss);
    p_miss = std::min(0.97, p_miss + o.occlusion_miss * occlusion);
    if (Hash01(o.seed, obj, vp, kMiss) < p_miss) continue;
    std::string label = type;
    const auto& similar = SimilarCategories(type);
    const double p_confuse = 2 * o.confusion * Hash01(o.seed, obj, kConfusability);
    const bool confused = !similar.empty() && Hash01(o.seed, obj, vp, kConfused) < p_confuse;
    if (confused) label = similar[static_cast<size_t>(Hash01(o.seed, obj, kAltLabel) * similar.size())];
    const double score = 0.9 - 0.25 * t - 0.3 * occlusion - (confused ? 0.2 : 0.0) + rng.Normal(0, o.score_noise);
    Detection d = fresh(obj, label, static_cast<float>(std::clamp(score, 0.05, 0.99)));
    // The object's own pixels, then (for a bleeding instance) a rim onto whatever lies around it
    // that is not another object: the support surface, the wall, the floor.
    const int bleed = Hash01(o.seed, obj, kBleeds) < o.bleed_share
                          ? 1 + static_cast<int>(Hash01(o.seed, obj, kBleedPx) * o.bleed_px) : 0;
    for (int v = s.v_min; v <= s.v_max; ++v) {
      for (int u = s.u_min; u <= s.u_max; ++u) {
        if (ids.ObjectOf(frame.instance[v * w + u]) == obj) add_pixels(d, u, v);
      }
    }
    for (int k = 0; k < bleed; ++k) {
      std::vector<int> rim;
      for (int v = std::max(0, d.v_min - 1); v <= std::min(h - 1, d.v_max + 1); ++v) {
        for (int u = std::max(0, d.u_min - 1); u <= std::min(w - 1, d.u_max + 1); ++u) {
          const int idx = v * w + u;
          if ((*mask)[idx] != 0 || ids.ObjectOf(frame.instance[idx]) >= 0) continue;
          const bool touches = (u > 0 && (*mask)[idx - 1] == d.mask_value) || (u + 1 < w && (*mask)[idx + 1] == d.mask_value) ||
                               (v > 0 && (*mask)[idx - w] == d.mask_value) || (v + 1 < h && (*mask)[idx + w] == d.mask_value);
          if (touches) rim.push_back(idx);
        }
      }
      for (int idx : rim) add_pixels(d, idx % w, idx / w);
    }
    // A partly hidden object may come out as two pieces, split across its longer side.
    if (occlusion > 0.4 && Hash01(o.seed, obj, vp, kFragment) < o.fragment_rate) {
      const bool wide = d.u_max - d.u_min >= d.v_max - d.v_min;
      const int cut = wide ? (d.u_min + d.u_max) / 2 : (d.v_min + d.v_max) / 2;
      Detection second = fresh(obj, label, d.score);
      Detection first = fresh(obj, label, d.score);
      first.mask_value = d.mask_value;
      int n1 = 0, n2 = 0;
      for (int v = d.v_min; v <= d.v_max; ++v) {
        for (int u = d.u_min; u <= d.u_max; ++u) {
          if ((*mask)[v * w + u] != d.mask_value) continue;
          if ((wide ? u : v) <= cut) {
            add_pixels(first, u, v);
            ++n1;
          } else {
            add_pixels(second, u, v);
            ++n2;
          }
        }
      }
      if (n1 >= o.min_pixels && n2 >= o.min_pixels) {
        out.push_back(first);
        out.push_back(second);
        continue;
      }
      for (auto& m : *mask) {
        if (m == second.mask_value) m = d.mask_value;  // too small to stand alone: one piece
      }
    }
    out.push_back(d);
  }
  if (o.faults) {
    // Touching detections of different objects may merge into one (the larger one's label).
    for (size_t a = 0; a < out.size(); ++a) {
      for (size_t b = a + 1; b < out.size(); ++b) {
        auto& da = out[a];
        auto& db = out[b];
        if (da.object < 0 || db.object < 0 || da.object == db.object) continue;
        const bool touch = da.u_min <= db.u_max + 2 && db.u_min <= da.u_max + 2 && da.v_min <= db.v_max + 2 && db.v_min <= da.v_max + 2;
        if (!touch || Hash01(o.seed, std::min(da.object, db.object) * 65536ull + std::max(da.object, db.object), vp, kMerge) >= o.merge_rate) {
          continue;
        }
        const int area_a = (da.u_max - da.u_min + 1) * (da.v_max - da.v_min + 1);
        const int area_b = (db.u_max - db.u_min + 1) * (db.v_max - db.v_min + 1);
        if (area_b > area_a) {
          da.label = db.label;
          da.object = db.object;
        }
        da.score = std::min(da.score, db.score);
        for (auto& m : *mask) {
          if (m == db.mask_value) m = da.mask_value;
        }
        da.u_min = std::min(da.u_min, db.u_min);
        da.v_min = std::min(da.v_min, db.v_min);
        da.u_max = std::max(da.u_max, db.u_max);
        da.v_max = std::max(da.v_max, db.v_max);
        db.object = -2;  // merged away
      }
    }
    out.erase(std::remove_if(out.begin(), out.end(), [](const Detection& d) { return d.object == -2; }), out.end());
    // Phantoms at their fixed places, when in view and not hidden behind something.
    const auto sites = PhantomSites(world.home(), o);
    for (size_t k = 0; k < sites.size(); ++k) {
      const Eigen::Vector3d c = camera_T_world * sites[k].position;
      if (c.z() < cam.min_depth_m || c.z() > 5.0) continue;
      const int pu = static_cast<int>(cam.fx * c.x() / c.z() + cam.cx), pv = static_cast<int>(cam.fy * c.y() / c.z() + cam.cy);
      if (pu < 0 || pv < 0 || pu >= w || pv >= h) continue;
      const uint16_t zmm = frame.depth_mm[pv * w + pu];
      if (zmm == 0 || std::fabs(zmm * 0.001 - c.z()) > 0.2) continue;  // occluded
      if (Hash01(o.seed, k, vp, kPhantomSeen) >= o.phantom_rate) continue;
      Detection d = fresh(-1, sites[k].label, static_cast<float>(std::clamp(0.5 + rng.Normal(0, o.score_noise), 0.05, 0.99)));
      const int r = std::max(3, static_cast<int>(cam.fx * 0.06 / c.z()));
      int pixels = 0;
      for (int v = std::max(0, pv - r); v <= std::min(h - 1, pv + r); ++v) {
        for (int u = std::max(0, pu - r); u <= std::min(w - 1, pu + r); ++u) {
          const int idx = v * w + u;
          if ((u - pu) * (u - pu) + (v - pv) * (v - pv) > r * r || (*mask)[idx] != 0 || frame.depth_mm[idx] == 0) continue;
          add_pixels(d, u, v);
          ++pixels;
        }
      }
      if (pixels >= o.min_pixels) {
        out.push_back(d);
      } else {
        for (auto& m : *mask) {
          if (m == d.mask_value) m = 0;
        }
      }
    }
  }
  // Mask values are 1..n in output order (merges and drops leave gaps otherwise).
  std::map<uint16_t, uint16_t> to;
  for (size_t i = 0; i < out.size(); ++i) to[out[i].mask_value] = static_cast<uint16_t>(i + 1);
  for (auto& m : *mask) {
    if (m == 0) continue;
    auto it = to.find(m);
    m = it == to.end() ? 0 : it->second;
  }
  for (size_t i = 0; i < out.size(); ++i) out[i].mask_value = static_cast<uint16_t>(i + 1);
  return out;
}

}  // namespace mnemo::world
