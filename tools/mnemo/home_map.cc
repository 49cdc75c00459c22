#include "home_map.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "world/household_stats.h"

namespace mnemo::tools {
namespace {

cv::Scalar RoomColor(world::RoomType t) {  // BGR, light enough for black text
  switch (t) {
    case world::RoomType::kKitchen: return {200, 235, 250};
    case world::RoomType::kLivingRoom: return {210, 245, 215};
    case world::RoomType::kBedroom: return {245, 225, 215};
    case world::RoomType::kBathroom: return {250, 245, 200};
  }
  return {240, 240, 240};
}

// "living_room" -> "living room", for the legend.
std::string LegendName(world::RoomType t) {
  std::string s = world::RoomTypeName(t);
  std::replace(s.begin(), s.end(), '_', ' ');
  return s;
}

const cv::Scalar kWall(60, 60, 60), kFurniture(175, 175, 175), kContainer(40, 40, 200), kTruth(30, 30, 220),
    kMemory(200, 90, 0), kPath(0, 140, 255), kStart(0, 160, 0), kText(20, 20, 20);
constexpr int kLegendWidth = 250, kTitleHeight = 34;

// Places labels so that they stay inside a given area (their room, clear of its walls) and do not
// overlap each other. The first candidate position that fits wins. When none fits, the label goes
// to the nearest free spot on rings around the thing it names, inside its area or else anywhere on
// the map, with a leader line back to it; when even that fails it is drawn at its first
// candidate over whatever is there. A label is never left out: a map that silently loses the
// name of a piece of furniture cannot be read against the run's text.
class LabelPlacer {
 public:
  LabelPlacer(cv::Mat* img, const cv::Rect& map) : img_(img), map_(map) {}

  /// `origin`: the thing the label names (a leader line starts there); `anchors`: centres of the
  /// text box to try first, in order. Returns how it was placed.
  enum class Placed { kAtAnchor, kWithLeader, kOverlapping };
  Placed Place(const std::string& text, cv::Point origin, const std::vector<cv::Point>& anchors, const cv::Rect& area,
               double scale, int thickness, const cv::Scalar& color, bool backdrop) {
    int base = 0;
    const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &base);
    auto box_at = [&](cv::Point a) {  // anchor = centre of the text box
      return cv::Rect(a.x - size.width / 2 - 2, a.y - size.height / 2 - 2, size.width + 4, size.height + base + 4);
    };
    auto fits = [&](const cv::Rect& box, const cv::Rect& in) {
      return (box & in) == box &&
             std::none_of(taken_.begin(), taken_.end(), [&](const cv::Rect& t) { return (t & box).area() > 0; });
    };
    for (const auto& a : anchors) {
      if (fits(box_at(a), area)) {
        Draw(text, box_at(a), size, scale, thickness, color, backdrop);
        return Placed::kAtAnchor;
      }
    }
    for (const cv::Rect& in : {area, map_}) {
      // Rings 14 px apart, out to 280 px (about 4.5 m at 60 px/m), 24 directions each.
      for (int r = 14; r <= 280; r += 14) {
        for (int k = 0; k < 24; ++k) {
          const double t = 2 * M_PI * k / 24;
          const cv::Rect box = box_at(origin + cv::Point(static_cast<int>(r * std::cos(t)), static_cast<int>(r * std::sin(t))));
          if (!fits(box, in)) continue;
          // The leader runs from the thing to the box's nearest edge point.
          const cv::Point edge(std::clamp(origin.x, box.x, box.x + box.width), std::clamp(origin.y, box.y, box.y + box.height));
          cv::line(*img_, origin, edge, color, 1, cv::LINE_AA);
          Draw(text, box, size, scale, thickness, color, backdrop);
          return Placed::kWithLeader;
        }
      }
    }
    Draw(text, box_at(anchors.empty() ? origin : anchors.front()), size, scale, thickness, color, backdrop);
    return Placed::kOverlapping;
  }
  void Reserve(const cv::Rect& r) { taken_.push_back(r); }

 private:
  void Draw(const std::string& text, const cv::Rect& box, cv::Size size, double scale, int thickness,
            const cv::Scalar& color, bool backdrop) {
    if (backdrop) cv::rectangle(*img_, box, cv::Scalar(255, 255, 255), cv::FILLED);
    cv::putText(*img_, text, cv::Point(box.x + 2, box.y + 2 + size.height), cv::FONT_HERSHEY_SIMPLEX, scale, color,
                thickness, cv::LINE_AA);
    taken_.push_back(box);
  }

  cv::Mat* img_;
  cv::Rect map_;  // the map's pixels (the legend and title are not for labels)
  std::vector<cv::Rect> taken_;
};

}  // namespace

// The legend at column `lx` (pixels), with a 1 m scale bar of `px` pixels.
void DrawLegend(cv::Mat* image, int lx, int px, const MapLayers& layers) {
  cv::Mat& img = *image;
  int ly = kTitleHeight + 10;
  auto entry = [&](const std::string& text, auto&& swatch) {
    swatch(cv::Point(lx + 10, ly + 8));
    cv::putText(img, text, cv::Point(lx + 28, ly + 13), cv::FONT_HERSHEY_SIMPLEX, 0.42, kText, 1, cv::LINE_AA);
    ly += 22;
  };
  cv::putText(img, "legend", cv::Point(lx, ly + 10), cv::FONT_HERSHEY_SIMPLEX, 0.5, kText, 1, cv::LINE_AA);
  ly += 22;
  for (auto t : {world::RoomType::kKitchen, world::RoomType::kLivingRoom, world::RoomType::kBedroom,
                 world::RoomType::kBathroom}) {
    entry(LegendName(t), [&](cv::Point c) { cv::rectangle(img, c - cv::Point(8, 7), c + cv::Point(8, 7), RoomColor(t), cv::FILLED); });
  }
  entry("wall", [&](cv::Point c) { cv::rectangle(img, c - cv::Point(8, 3), c + cv::Point(8, 3), kWall, cv::FILLED); });
  entry("furniture", [&](cv::Point c) {
    cv::rectangle(img, c - cv::Point(8, 6), c + cv::Point(8, 6), kFurniture, cv::FILLED);
    cv::rectangle(img, c - cv::Point(8, 6), c + cv::Point(8, 6), cv::Scalar(90, 90, 90), 1);
  });
  entry("container (opens)", [&](cv::Point c) {
    cv::rectangle(img, c - cv::Point(8, 6), c + cv::Point(8, 6), kFurniture, cv::FILLED);
    cv::rectangle(img, c - cv::Point(8, 6), c + cv::Point(8, 6), kContainer, 2);
  });
  entry(layers.truth_objects ? "object (truth, at the end)" : "object (truth)",
        [&](cv::Point c) { cv::circle(img, c, 4, kTruth, cv::FILLED, cv::LINE_AA); });
  if (!layers.memory_entities.empty()) {
    entry("object in memory", [&](cv::Point c) {
      cv::line(img, c + cv::Point(-5, -5), c + cv::Point(5, 5), kMemory, 2, cv::LINE_AA);
      cv::line(img, c + cv::Point(-5, 5), c + cv::Point(5, -5), kMemory, 2, cv::LINE_AA);
    });
  }
  if (!layers.path.empty()) {
    entry("robot path", [&](cv::Point c) { cv::line(img, c - cv::Point(8, 0), c + cv::Point(8, 0), kPath, 2, cv::LINE_AA); });
  }
  entry("robot start", [&](cv::Point c) { cv::circle(img, c, 6, kStart, cv::FILLED, cv::LINE_AA); });
  ly += 8;
  // Scale bar: 1 m.
  cv::line(img, cv::Point(lx + 2, ly + 8), cv::Point(lx + 2 + px, ly + 8), kText, 2);
  cv::putText(img, "1 m", cv::Point(lx + px + 10, ly + 13), cv::FONT_HERSHEY_SIMPLEX, 0.42, kText, 1, cv::LINE_AA);
}

cv::Mat DrawHomeMap(const world::Home& home, const MapLayers& layers, LabelCounts* counts) {
  const int px = layers.px_per_m;
  const double margin = 0.5;
  const int map_w = static_cast<int>((home.bounds.sizes().x() + 2 * margin) * px);
  const int map_h = static_cast<int>((home.bounds.sizes().y() + 2 * margin) * px);
  const int H = std::max(map_h + kTitleHeight, 420);
  cv::Mat img(H, map_w + kLegendWidth, CV_8UC3, cv::Scalar(255, 255, 255));
  // World (x east, y north, metres, relative to the home's bounds) -> image pixels.
  auto P = [&](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>((p.x() - home.bounds.min().x() + margin) * px),
                     kTitleHeight + static_cast<int>(map_h - (p.y() - home.bounds.min().y() + margin) * px));
  };
  auto Box = [&](const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
    const cv::Point a = P(lo), b = P(hi);
    return cv::Rect(cv::Point(std::min(a.x, b.x), std::min(a.y, b.y)), cv::Point(std::max(a.x, b.x), std::max(a.y, b.y)));
  };
  if (!layers.title.empty()) {
    cv::putText(img, layers.title, cv::Point(8, 24), cv::FONT_HERSHEY_SIMPLEX, 0.6, kText, 1, cv::LINE_AA);
  }
  for (const auto& r : home.rooms) cv::rectangle(img, Box(r.box.min(), r.box.max()), RoomColor(r.type), cv::FILLED);
  for (const auto& f : home.furniture) {
    const cv::Rect b = Box(f.box.min().head<2>(), f.box.max().head<2>());
    const bool container = f.kind == world::ReceptacleKind::kContainer;
    cv::rectangle(img, b, kFurniture, cv::FILLED);
    cv::rectangle(img, b, container ? kContainer : cv::Scalar(90, 90, 90), container ? 2 : 1);
  }
  for (const auto& w : home.walls) {
    cv::rectangle(img, Box(w.box.min().head<2>(), w.box.max().head<2>()), kWall, cv::FILLED);
  }
  for (size_t k = 1; k < layers.path.size(); ++k) {
    cv::line(img, P(layers.path[k - 1]), P(layers.path[k]), kPath, 2, cv::LINE_AA);
  }
  cv::circle(img, P(home.start), 7, kStart, cv::FILLED, cv::LINE_AA);

  std::vector<MapPoint> truth;
  if (layers.truth_objects) {
    truth = *layers.truth_objects;
  } else {
    for (size_t o = 0; o < home.objects.size(); ++o) {
      truth.push_back({home.initial[o].position.head<2>(), home.objects[o].id});
    }
  }
  for (const auto& t : truth) cv::circle(img, P(t.xy), 4, kTruth, cv::FILLED, cv::LINE_AA);
  for (const auto& m : layers.memory_entities) {
    const cv::Point c = P(m.xy);
    cv::line(img, c + cv::Point(-5, -5), c + cv::Point(5, 5), kMemory, 2, cv::LINE_AA);
    cv::line(img, c + cv::Point(-5, 5), c + cv::Point(5, -5), kMemory, 2, cv::LINE_AA);
  }

  // Labels: rooms first (they matter most), then furniture, then objects, each kept inside its
  // room's interior (the room box minus its walls) and off every label already placed.
  LabelPlacer labels(&img, cv::Rect(0, kTitleHeight, map_w, map_h));
  LabelCounts placed;
  auto count = [&placed](LabelPlacer::Placed how) {
    switch (how) {
      case LabelPlacer::Placed::kAtAnchor: ++placed.at_anchor; break;
      case LabelPlacer::Placed::kWithLeader: ++placed.with_leader; break;
      case LabelPlacer::Placed::kOverlapping: ++placed.overlapping; break;
    }
  };
  auto interior = [&](int room) {
    if (room < 0) return cv::Rect(0, kTitleHeight, map_w, map_h);
    const auto& b = home.rooms[room].box;
    const Eigen::Vector2d inset(0.12, 0.12);  // walls are ~0.1 m thick, centred on the room edge
    return Box(b.min() + inset, b.max() - inset);
  };
  for (size_t i = 0; i < home.rooms.size(); ++i) {
    const auto& r = home.rooms[i];
    const cv::Rect in = interior(static_cast<int>(i));
    const std::string text = r.id;
    std::vector<cv::Point> anchors;
    for (double fy : {0.12, 0.5, 0.88}) {
      for (double fx : {0.5, 0.3, 0.7}) anchors.emplace_back(in.x + static_cast<int>(fx * in.width), in.y + static_cast<int>(fy * in.height));
    }
    count(labels.Place(text, anchors[4], anchors, in, 0.55, 2, kText, false));
  }
  for (const auto& f : home.furniture) {
    const cv::Rect b = Box(f.box.min().head<2>(), f.box.max().head<2>());
    const cv::Point c(b.x + b.width / 2, b.y + b.height / 2);
    count(labels.Place(f.id, c, {c, c + cv::Point(0, b.height / 2 + 9), c - cv::Point(0, b.height / 2 + 9),
                        c + cv::Point(b.width / 2 + 40, 0), c - cv::Point(b.width / 2 + 40, 0)},
                       interior(f.room), 0.38, 1, kText, true));
  }
  for (const auto& t : truth) {
    const cv::Point c = P(t.xy);
    count(labels.Place(t.label, c, {c + cv::Point(0, 12), c - cv::Point(0, 12), c + cv::Point(40, 0), c - cv::Point(40, 0)},
                       interior(home.RoomAt(t.xy)), 0.33, 1, kTruth, true));
  }

  DrawLegend(&img, map_w + 12, px, layers);  // to the right of the map
  if (counts) *counts = placed;
  return img;
}

}  // namespace mnemo::tools
