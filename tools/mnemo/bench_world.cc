#include "bench_world.h"

#include <cstdio>
#include <iostream>

#include "bench_util.h"
#include "sim_source.h"
#include "world/detector.h"
#include "world/raycast.h"
#include "world/renderer.h"

namespace mnemo::tools {
namespace {

struct Options {
  std::string seeds = "0-49";
  int frames = 120;          // frames per resolution
  int baseline_frames = 4;   // ray-cast frames per resolution (slow)
};

// Realistic views: exploring every room of a few homes.
std::vector<std::pair<uint64_t, world::RobotPose>> TourViews(uint64_t first, uint64_t last, size_t want) {
  std::vector<std::pair<uint64_t, world::RobotPose>> views;
  for (uint64_t s = first; s <= last && views.size() < want; ++s) {
    world::World w(world::GenerateHome(s));
    for (const auto& room : w.home().rooms) {
      for (const auto& v : w.Execute({world::Skill::kExplore, {room.id}}).views) views.push_back({s, v});
    }
  }
  if (views.size() > want) {
    // Spread the sample over all of them.
    std::vector<std::pair<uint64_t, world::RobotPose>> picked;
    for (size_t k = 0; k < want; ++k) picked.push_back(views[k * views.size() / want]);
    views = picked;
  }
  return views;
}

nlohmann::json BenchResolution(int width, int height, const Options& o, uint64_t first, uint64_t last) {
  const auto views = TourViews(first, last, static_cast<size_t>(o.frames));
  std::vector<double> render_ms, pipeline_ms, raycast_ms;
  int64_t compared = 0, agree = 0;
  uint64_t current = ~0ull;
  std::unique_ptr<world::World> w;
  std::unique_ptr<world::Renderer> r, plain;  // plain: the portable raster kernel, the baseline
  world::RenderedFrame f, plain_frame;
  // The simulator's fast kernels against their plain forms on the same views, in this run: their
  // times, and every frame compared bit for bit (world.md, "Frames").
  std::vector<double> plain_render_ms, noise_ms, plain_noise_ms;
  int differing = 0;
  world::Rng rng(7);
  std::vector<uint16_t> mask, depth, inst;
  const world::DetectorOptions faulty;
  const world::NoiseOptions noise;
  for (size_t k = 0; k < views.size(); ++k) {
    if (views[k].first != current) {
      current = views[k].first;
      w = std::make_unique<world::World>(world::GenerateHome(current));
      r = std::make_unique<world::Renderer>(w->home(), world::CameraModel::Kinect(width, height));
      plain = std::make_unique<world::Renderer>(w->home(), world::CameraModel::Kinect(width, height),
                                                world::RasterKernel::kPortable);
    }
    const auto pose = w->CameraPose(views[k].second);
    render_ms.push_back(TimeMs([&] { r->Render(*w, pose, &f); }));
    plain_render_ms.push_back(TimeMs([&] { plain->Render(*w, pose, &plain_frame); }));
    bool same = f.rgb == plain_frame.rgb && f.depth_mm == plain_frame.depth_mm && f.instance == plain_frame.instance;
    pipeline_ms.push_back(render_ms.back() + TimeMs([&] { world::Detect(*w, r->ids(), f, r->camera(), pose, faulty, rng, &mask); }));
    world::Rng plain_rng = rng;  // the same draws for both noise kernels
    std::vector<uint16_t> plain_depth = f.depth_mm;
    noise_ms.push_back(TimeMs([&] { world::ApplyDepthNoise(noise, rng, &f.depth_mm); }));
    pipeline_ms.back() += noise_ms.back();
    plain_noise_ms.push_back(TimeMs([&] {
      world::detail::ApplyDepthNoiseWith(world::detail::NoiseKernel::kPortable, noise, plain_rng, &plain_depth);
    }));
    same = same && plain_depth == f.depth_mm && plain_rng.state() == rng.state();
    differing += same ? 0 : 1;
    if (static_cast<int>(raycast_ms.size()) < o.baseline_frames && k % 7 == 0) {
      r->Render(*w, pose, &f);  // noiseless again for the comparison
      raycast_ms.push_back(TimeMs([&] { world::RaycastDepth(w->home(), *w, r->camera(), r->ids(), pose, &depth, &inst); }));
      for (size_t i = 0; i < depth.size(); ++i) {
        ++compared;
        agree += std::abs(static_cast<int>(depth[i]) - static_cast<int>(f.depth_mm[i])) <= 10 && inst[i] == f.instance[i];
      }
    }
  }
  const double p50 = Percentile(render_ms, 0.5);
  return {{"width", width},
          {"height", height},
          {"render_ms", Summary(render_ms)},
          {"pipeline_ms", Summary(pipeline_ms)},
          {"baseline_raycast_ms", Summary(raycast_ms)},
          {"plain_kernels",
           {{"render_ms", Summary(plain_render_ms)},
            {"noise_ms", Summary(plain_noise_ms)},
            {"fast_noise_ms", Summary(noise_ms)},
            {"render_speedup", p50 > 0 ? Percentile(plain_render_ms, 0.5) / p50 : 0.0},
            {"noise_speedup", Percentile(noise_ms, 0.5) > 0 ? Percentile(plain_noise_ms, 0.5) / Percentile(noise_ms, 0.5) : 0.0},
            {"frames_differing", differing}}},
          {"speedup_vs_raycast", p50 > 0 ? Percentile(raycast_ms, 0.5) / p50 : 0.0},
          {"raycast_agreement", compared ? static_cast<double>(agree) / compared : 0.0}};
}

// Frames per second of the camera_source core: skills executed, every view rendered, detected,
// noised and handed to a sink (the DDS write itself is measured by `bench transport`).
double CoreFps(int width, int height, uint64_t seed) {
  camera_source::SimOptions so;
  so.home_seed = seed;
  so.width = width;
  so.height = height;
  uint64_t frames = 0;
  camera_source::SimSource sim(so, [&](const camera_source::SimFrame&) { ++frames; });
  const auto t0 = std::chrono::steady_clock::now();
  for (const auto& room : sim.home().rooms) sim.ExecuteStep({{world::Skill::kExplore, {room.id}}}, {});
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s > 0 ? frames / s : 0.0;
}

int Run(const Options& o) {
  uint64_t first, last;
  if (!ParseSeedRange(o.seeds, &first, &last) || o.frames <= 0 || o.baseline_frames < 0) {
    std::fprintf(stderr, "bench world: --seeds takes A-B, --frames > 0\n");
    return 2;
  }
  std::vector<double> gen_ms, rooms, receptacles, objects;
  for (uint64_t s = first; s <= last; ++s) {
    world::Home h;
    gen_ms.push_back(TimeMs([&] { h = world::GenerateHome(s); }));
    rooms.push_back(h.rooms.size());
    receptacles.push_back(h.furniture.size());
    objects.push_back(h.objects.size());
  }
  nlohmann::json render = nlohmann::json::array();
  render.push_back(BenchResolution(320, 240, o, first, last));
  render.push_back(BenchResolution(640, 480, o, first, last));
  nlohmann::json out = {
      {"benchmark", "world"},
      {"config", {{"seeds", o.seeds}, {"frames_per_resolution", o.frames}, {"baseline_frames", o.baseline_frames}}},
      {"generation_ms", Summary(gen_ms)},
      {"homes",
       {{"rooms", Summary(rooms)}, {"receptacles", Summary(receptacles)}, {"objects", Summary(objects)},
        {"receptacles_p10", Percentile(receptacles, 0.1)}, {"receptacles_p90", Percentile(receptacles, 0.9)},
        {"objects_p10", Percentile(objects, 0.1)}, {"objects_p90", Percentile(objects, 0.9)}}},
      {"render", render},
      {"camera_source_core_fps", {{"320x240", CoreFps(320, 240, first)}, {"640x480", CoreFps(640, 480, first)}}},
  };
  BenchResults results;
  results.AtMost("home generation p50", Percentile(gen_ms, 0.5), 50.0, std::nullopt, " ms");
  results.AtMost("render p50, 320x240", render[0]["render_ms"]["p50"].get<double>(), 10.0, std::nullopt, " ms");
  results.AtMost("render p50, 640x480", render[1]["render_ms"]["p50"].get<double>(), 40.0, std::nullopt, " ms");
  results.AtMost("frames the fast and plain kernels render or noise differently",
                 render[0]["plain_kernels"]["frames_differing"].get<int>() + render[1]["plain_kernels"]["frames_differing"].get<int>(), 0);
  PrintBenchJson(out, results);
  return 0;
}

}  // namespace

void AddWorldBench(CLI::App& bench, int* exit_code) {
  auto o = std::make_shared<Options>();
  auto* cmd = bench.add_subcommand("world", "home generation, rendering (vs ray casting), camera_source core fps");
  cmd->add_option("--seeds", o->seeds, "home seeds, A-B inclusive")->capture_default_str();
  cmd->add_option("--frames", o->frames, "rendered frames per resolution")->capture_default_str();
  cmd->add_option("--baseline-frames", o->baseline_frames, "ray-cast baseline frames per resolution")->capture_default_str();
  cmd->callback([o, exit_code] { *exit_code = Run(*o); });
}

}  // namespace mnemo::tools
