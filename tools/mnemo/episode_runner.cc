#include "episode_runner.h"

#include <cstdio>
#include <cstdlib>

#include "bench_util.h"
#include "training_homes.h"

namespace mnemo::tools {

bool FeedFrame(const camera_source::SimFrame& f, memory::Memory* memory, memory::GeometricProposer* proposer,
               memory::FrameReport* report, std::string* error) {
  memory::FrameView view;
  view.width = f.image.width;
  view.height = f.image.height;
  view.fx = f.camera.fx;
  view.fy = f.camera.fy;
  view.cx = f.camera.cx;
  view.cy = f.camera.cy;
  view.depth = f.image.depth_mm.data();
  view.world_T_camera = f.world_T_camera;  // the noisy pose the robot believes
  view.seq = f.seq;
  std::vector<memory::DetectionView> dets;
  for (const auto& d : f.detections) dets.push_back({d.label, d.score, d.u_min, d.v_min, d.u_max, d.v_max, d.mask_value});
  return proposer->ProcessFrame(memory, view, dets, f.mask.data(), report, error);
}

std::vector<memory::Furniture> StaticFurniture(const world::Home& home) {
  std::vector<memory::Furniture> out;
  for (const auto& f : home.furniture) out.push_back({f.id, f.type, home.rooms[f.room].id, f.box, f.openable, false});
  return out;
}

EpisodeOutcome RunEpisode(const EpisodeSpec& spec, const planning::LikelihoodProvider& likelihood) {
  camera_source::SimOptions so;
  so.home_seed = spec.home_seed;
  so.detector.faults = spec.faulty_detector;
  so.world.person_rate = spec.person_rate;
  memory::Memory mem;
  memory::GeometricProposer prop;
  bool ready = false;
  auto sink = [&](const camera_source::SimFrame& f) {
    if (!ready) return;
    memory::FrameReport rep;
    std::string error;
    FeedFrame(f, &mem, &prop, &rep, &error);
  };
  camera_source::SimSource sim(so, sink);
  mem.Reset(StaticFurniture(sim.home()));
  ready = true;
  sim.SetTask(spec.task);
  sim.EmitCurrentView();

  const planning::ReceptacleMap map = ReceptacleMapOf(sim.home());
  planner::TaskPlanner tp(map, likelihood, spec.planner);
  std::vector<planner::Goal> goals;
  for (const auto& g : spec.task.goals) goals.push_back({g.predicate, g.subject, g.target, g.all});
  tp.Reset(goals);
  if (spec.planner.strategy == planning::SearchStrategy::kOracle) {
    std::map<std::string, std::vector<int>> truth;
    for (size_t o = 0; o < sim.home().objects.size(); ++o) truth[sim.home().objects[o].type].push_back(sim.home().initial[o].furniture);
    tp.SetOracleTruth(truth);
  }
  EpisodeOutcome out;
  for (int guard = 0; guard < 200; ++guard) {
    planner::MemoryView view;
    for (const auto& [id, e] : mem.entities()) {
      if (e.is_static) continue;
      view.objects.push_back({e.name, e.category, e.centroid, e.state, e.relation, e.target});
    }
    for (const auto& f : mem.furniture()) {
      if (f.openable) view.open[f.id] = f.open;
    }
    planner::Step step;
    out.decision_ms.push_back(TimeMs([&] { step = tp.Next(view, sim.world().state().robot.xy); }));
    std::vector<world::SkillCall> calls;
    for (const auto& c : step.calls) {
      const auto skill = world::ParseSkillName(c.name);
      if (skill) calls.push_back({*skill, c.args, c.target_position});
    }
    std::vector<world::Predicate> target;
    for (const auto& t : step.target) target.push_back({t.name, t.args.empty() ? "" : t.args[0], t.args.size() > 1 ? t.args[1] : "", false});
    const auto r = sim.ExecuteStep(calls, target);
    if (std::getenv("MNEMO_DEBUG_EPISODE")) {
      std::fprintf(stderr, "  step %s: %s -> %s %s\n", step.kind.c_str(), planning::FormatCalls(step.calls).c_str(),
                   r.success ? "ok" : "FAIL", r.failure_reason.c_str());
    }
    const Eigen::Isometry3d base = sim.world().BasePose();
    prop.OnRobotPose(&mem, base);
    // What the robot's own successful calls imply, as the memory service does from results.
    for (uint32_t k = 0; k < r.calls_executed && k < step.calls.size(); ++k) prop.ApplyAction(&mem, step.calls[k].name, step.calls[k].args);
    prop.OnRobotPose(&mem, base);
    tp.OnResult(step, r.success, r.failure_reason);
    if (r.episode_done || step.kind == "done") break;
  }
  const auto j = sim.JudgeTask();
  if (std::getenv("MNEMO_DEBUG_EPISODE")) {
    for (size_t o = 0; o < sim.home().objects.size(); ++o) {
      const auto& ob = sim.home().objects[o];
      for (const auto& g : spec.task.goals) {
        if (ob.type != g.subject) continue;
        const auto& pl = sim.world().state().placements[o];
        std::fprintf(stderr, "  truth %s at %s (%.2f %.2f %.2f) observed=%d\n", ob.id.c_str(),
                     pl.furniture >= 0 ? sim.home().furniture[pl.furniture].id.c_str() : "hand", pl.position.x(),
                     pl.position.y(), pl.position.z(), (int)sim.observed_objects().count(static_cast<int>(o)));
      }
    }
    for (const auto& [id, e] : mem.entities()) {
      if (!e.is_static) std::fprintf(stderr, "  memory %s %s (%.2f %.2f %.2f) %s %s\n", e.name.c_str(), e.state.c_str(), e.centroid.x(), e.centroid.y(), e.centroid.z(), e.relation.c_str(), e.target.c_str());
    }
  }
  out.success = j.evaluation.success;
  out.percent_complete = j.evaluation.percent_complete;
  out.sim_steps = j.sim_steps;
  out.planning_cycles = j.planning_cycles;
  out.rearrangements = j.rearrangements;
  out.extraneous = j.extraneous;
  out.travel_m = j.travel_m;
  out.reason = tp.last_reason();
  return out;
}

}  // namespace mnemo::tools
