#include "draw.h"

#include "home_map.h"

#include <cstdio>
#include <iostream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "world/detector.h"
#include "world/home.h"
#include "world/renderer.h"
#include "world/world.h"

namespace mnemo::tools {
namespace {

using world::Home;

// A tour that explores every room in order: the robot's path for the picture.
std::vector<Eigen::Vector2d> Tour(world::World& w) {
  std::vector<Eigen::Vector2d> path{w.state().robot.xy};
  for (const auto& room : w.home().rooms) {
    auto out = w.Execute({world::Skill::kExplore, {room.id}});
    path.insert(path.end(), out.route.begin(), out.route.end());  // the floor driven, through doors
  }
  return path;
}

int DrawHome(uint64_t seed, const std::string& out_path, int px_per_m, bool tour) {
  const Home home = world::GenerateHome(seed);
  world::World w(home);
  MapLayers layers;
  layers.px_per_m = px_per_m;
  layers.title = home.id + (tour ? ": an exploration tour of every room" : "");
  if (tour) layers.path = Tour(w);
  const cv::Mat img = DrawHomeMap(home, layers);
  if (!cv::imwrite(out_path, img)) {
    std::cerr << "mnemo draw home: cannot write " << out_path << "\n";
    return 1;
  }
  std::printf("{\"home\": \"%s\", \"rooms\": %zu, \"receptacles\": %zu, \"objects\": %zu, \"png\": \"%s\"}\n",
              home.id.c_str(), home.rooms.size(), home.furniture.size(), home.objects.size(), out_path.c_str());
  return 0;
}

int DrawFrame(uint64_t seed, const std::string& prefix, int width, int height, const std::string& room_id) {
  const Home home = world::GenerateHome(seed);
  world::World w(home);
  const std::string target = room_id.empty() ? home.rooms[0].id : room_id;
  auto out = w.Execute({world::Skill::kExplore, {target}});
  if (!out.success) {
    std::cerr << "mnemo draw frame: " << out.reason << "\n";
    return 1;
  }
  world::Renderer renderer(home, world::CameraModel::Kinect(width, height));
  world::RenderedFrame frame;
  world::Rng rng(seed);
  std::vector<uint16_t> mask;
  world::DetectorOptions gt;
  gt.faults = false;
  // Of the look-around views, the one that sees the most objects.
  size_t best = out.views.size() - 1, best_n = 0;
  for (size_t k = out.views.size() >= 8 ? out.views.size() - 8 : 0; k < out.views.size(); ++k) {
    renderer.Render(w, w.CameraPose(out.views[k]), &frame);
    const size_t n = world::Detect(w, renderer.ids(), frame, renderer.camera(), w.CameraPose(out.views[k]), gt, rng, &mask).size();
    if (n > best_n) {
      best_n = n;
      best = k;
    }
  }
  renderer.Render(w, w.CameraPose(out.views[best]), &frame);
  const auto dets = world::Detect(w, renderer.ids(), frame, renderer.camera(), w.CameraPose(out.views[best]), world::DetectorOptions{}, rng, &mask);
  cv::Mat rgb(height, width, CV_8UC3, frame.rgb.data());
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  for (const auto& d : dets) {
    cv::rectangle(bgr, cv::Point(d.u_min, d.v_min), cv::Point(d.u_max, d.v_max), cv::Scalar(0, 255, 255), 1);
    cv::putText(bgr, d.label, cv::Point(d.u_min, std::max(8, d.v_min - 2)), cv::FONT_HERSHEY_PLAIN, 0.7,
                cv::Scalar(0, 255, 255), 1);
  }
  cv::Mat depth(height, width, CV_16UC1, frame.depth_mm.data());
  cv::Mat inst(height, width, CV_16UC1, frame.instance.data());
  cv::Mat inst_vis;
  inst.convertTo(inst_vis, CV_8U, 255.0 / std::max<size_t>(1, home.furniture.size() + home.objects.size()));
  cv::applyColorMap(inst_vis, inst_vis, cv::COLORMAP_JET);
  bool ok = cv::imwrite(prefix + "_rgb.png", bgr) && cv::imwrite(prefix + "_depth.png", depth) &&
            cv::imwrite(prefix + "_instance.png", inst_vis);
  if (!ok) {
    std::cerr << "mnemo draw frame: cannot write " << prefix << "_*.png\n";
    return 1;
  }
  std::printf("{\"room\": \"%s\", \"detections\": %zu, \"rgb\": \"%s_rgb.png\", \"depth_mm\": \"%s_depth.png\", "
              "\"instance\": \"%s_instance.png\"}\n",
              target.c_str(), dets.size(), prefix.c_str(), prefix.c_str(), prefix.c_str());
  return 0;
}

}  // namespace

void AddDrawCommands(CLI::App& app, int* exit_code) {
  auto* draw = app.add_subcommand("draw", "pictures of the simulated world (PNG)");
  draw->require_subcommand(1);
  struct Opts {
    uint64_t seed = 0;
    std::string out = "home.png";
    int px = 60;
    bool tour = true;
    std::string prefix = "frame";
    int width = 640, height = 480;
    std::string room;
  };
  auto o = std::make_shared<Opts>();
  auto* home = draw->add_subcommand("home", "top-down map: rooms, doors, furniture, objects, a tour path");
  home->add_option("--seed", o->seed, "home seed")->capture_default_str();
  home->add_option("--out", o->out, "PNG path")->capture_default_str();
  home->add_option("--px-per-m", o->px, "scale")->capture_default_str();
  home->add_flag("--tour,!--no-tour", o->tour, "draw the path of a tour exploring every room");
  home->callback([o, exit_code] { *exit_code = DrawHome(o->seed, o->out, o->px, o->tour); });
  auto* frame = draw->add_subcommand("frame", "a rendered RGB (with detections), depth (16-bit mm) and instance image");
  frame->add_option("--seed", o->seed, "home seed")->capture_default_str();
  frame->add_option("--prefix", o->prefix, "writes PREFIX_rgb.png, PREFIX_depth.png, PREFIX_instance.png")->capture_default_str();
  frame->add_option("--width", o->width)->capture_default_str();
  frame->add_option("--height", o->height)->capture_default_str();
  frame->add_option("--room", o->room, "room id to look around in (default: the first)");
  frame->callback([o, exit_code] { *exit_code = DrawFrame(o->seed, o->prefix, o->width, o->height, o->room); });
}

}  // namespace mnemo::tools
