#include "world/detector.h"

#include <algorithm>
#include <map>

namespace mnemo::world {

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
                              const DetectorOptions& o, Rng& rng, std::vector<uint16_t>* mask) {
  const int w = frame.width, h = frame.height;
  struct Stats {
    int pixels = 0;
    int u_min = 1 << 30, v_min = 1 << 30, u_max = -1, v_max = -1;
    double depth_sum = 0;
    int depth_n = 0;
  };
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
  for (const auto& [obj, s] : seen) {
    if (s.pixels < o.min_pixels || obj == world.state().held) continue;  // the held object is not "seen"
    Detection d;
    d.object = obj;
    d.label = world.home().objects[obj].type;
    d.u_min = s.u_min;
    d.v_min = s.v_min;
    d.u_max = s.u_max;
    d.v_max = s.v_max;
    if (o.faults) {
      const double dist = s.depth_n > 0 ? s.depth_sum / s.depth_n : o.far_m;
      const double t = std::clamp((dist - o.near_m) / (o.far_m - o.near_m), 0.0, 1.0);
      double p_miss = o.miss_near + (o.miss_far - o.miss_near) * t;
      if (std::max(s.u_max - s.u_min + 1, s.v_max - s.v_min + 1) < o.small_px) p_miss = std::max(p_miss, o.small_miss);
      if (rng.Bernoulli(p_miss)) continue;
      const auto& similar = SimilarCategories(d.label);
      if (!similar.empty() && rng.Bernoulli(o.confusion)) d.label = similar[rng.Index(similar.size())];
      d.score = static_cast<float>(0.5 + 0.5 * rng.Uniform());
    }
    d.mask_value = static_cast<uint16_t>(out.size() + 1);
    for (int v = s.v_min; v <= s.v_max; ++v) {
      for (int u = s.u_min; u <= s.u_max; ++u) {
        if (ids.ObjectOf(frame.instance[v * w + u]) == obj) (*mask)[v * w + u] = d.mask_value;
      }
    }
    out.push_back(d);
  }
  if (o.faults && rng.Bernoulli(o.spurious_per_frame) && !world.home().objects.empty()) {
    // A phantom: a small patch on some furniture surface, labelled as a random object type.
    const int bw = rng.Int(12, 40), bh = rng.Int(12, 40);
    const int u0 = rng.Int(0, std::max(0, w - bw - 1)), v0 = rng.Int(0, std::max(0, h - bh - 1));
    Detection d;
    d.label = world.home().objects[rng.Index(world.home().objects.size())].type;
    d.score = static_cast<float>(0.5 + 0.3 * rng.Uniform());
    d.mask_value = static_cast<uint16_t>(out.size() + 1);
    int pixels = 0;
    d.u_min = u0 + bw;
    d.v_min = v0 + bh;
    for (int v = v0; v < v0 + bh; ++v) {
      for (int u = u0; u < u0 + bw; ++u) {
        const int idx = v * w + u;
        if ((*mask)[idx] != 0 || frame.depth_mm[idx] == 0 || ids.FurnitureOf(frame.instance[idx]) < 0) continue;
        (*mask)[idx] = d.mask_value;
        ++pixels;
        d.u_min = std::min(d.u_min, u);
        d.v_min = std::min(d.v_min, v);
        d.u_max = std::max(d.u_max, u);
        d.v_max = std::max(d.v_max, v);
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
  return out;
}

}  // namespace mnemo::world
