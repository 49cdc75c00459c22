#include "camera_source_msg.h"

#include <cmath>


#include "dds/convert.h"
#include "dds/skills.h"
#include "dds/world_msg.h"
#include "frame_codec.h"

namespace mnemo::camera_source {
namespace {

msg::RoomType ToMsg(world::RoomType t) {
  switch (t) {
    case world::RoomType::kKitchen: return msg::ROOM_KITCHEN;
    case world::RoomType::kLivingRoom: return msg::ROOM_LIVING_ROOM;
    case world::RoomType::kBedroom: return msg::ROOM_BEDROOM;
    case world::RoomType::kBathroom: return msg::ROOM_BATHROOM;
  }
  return msg::ROOM_OTHER;
}

msg::Vector2 V2(const Eigen::Vector2d& v) {
  msg::Vector2 m;
  m.x(v.x());
  m.y(v.y());
  return m;
}

}  // namespace

bool ToWorld(msg::Skill s, world::Skill* out) {
  const char* name = dds::SkillName(s);
  const auto skill = name ? world::ParseSkillName(name) : std::nullopt;
  if (skill) *out = *skill;
  return skill.has_value();
}

msg::CameraIntrinsics IntrinsicsOf(const SimFrame& f) {
  msg::CameraIntrinsics k;
  k.width(f.image.width);
  k.height(f.image.height);
  k.fx(f.camera.fx);
  k.fy(f.camera.fy);
  k.cx(f.camera.cx);
  k.cy(f.camera.cy);
  k.depth_scale(0.001);
  return k;
}

msg::Time StampOf(const SimFrame& f) {
  msg::Time stamp = dds::NowTime();
  if (f.stamp_ns > 0) {
    stamp.sec(f.stamp_ns / 1000000000);
    stamp.nanosec(static_cast<uint32_t>(f.stamp_ns % 1000000000));
  }
  return stamp;
}

namespace {
// The simulated detector's boxes, as far as the IDL bound (128) holds them.
std::vector<msg::Detection> DetectionsOf(const SimFrame& f) {
  std::vector<msg::Detection> out;
  for (const auto& det : f.detections) {
    if (out.size() >= 128) break;
    msg::Detection md;
    md.label(det.label.substr(0, 47));
    md.score(det.score);
    md.u_min(det.u_min);
    md.v_min(det.v_min);
    md.u_max(det.u_max);
    md.v_max(det.v_max);
    md.mask_value(det.mask_value);
    out.push_back(md);
  }
  return out;
}
}  // namespace

void FillFrame(const SimFrame& f, const std::string& robot, const std::string& episode, const msg::Time& stamp,
               const msg::CameraIntrinsics& k, msg::Frame* out) {
  auto& m = *out;
  m.robot_id(robot);
  m.episode_id(episode);
  m.seq(f.seq);
  m.stamp(stamp);
  m.world_T_camera(dds::ToMsg(f.world_T_camera));
  m.intrinsics(k);
  m.color_encoding("rgb8");
  m.depth_encoding("16UC1");
  m.color().assign(f.image.rgb.begin(), f.image.rgb.end());
  const auto* d = reinterpret_cast<const uint8_t*>(f.image.depth_mm.data());
  m.depth().assign(d, d + f.image.depth_mm.size() * 2);  // little-endian hosts (x86, arm64)
  const auto* mk = reinterpret_cast<const uint8_t*>(f.mask.data());
  m.mask().assign(mk, mk + f.mask.size() * 2);
  m.detections(DetectionsOf(f));
}

bool CompressFrame(const SimFrame& f, const std::string& robot, const std::string& episode, const msg::Time& stamp,
                   const msg::CameraIntrinsics& k, int jpeg_quality, msg::CompressedFrame* out, std::string* error) {
  auto& c = *out;
  const int w = f.image.width, h = f.image.height;
  c.robot_id(robot);
  c.episode_id(episode);
  c.seq(f.seq);
  c.stamp(stamp);
  c.world_T_camera(dds::ToMsg(f.world_T_camera));
  c.intrinsics(k);
  c.color_format("jpeg");
  c.depth_format("png16");
  // The mask's values mean nothing without the boxes that name them.
  c.detections(DetectionsOf(f));
  return EncodeJpeg(f.image.rgb.data(), w, h, jpeg_quality, &c.color(), error) &&
         EncodePng16(f.image.depth_mm.data(), w, h, &c.depth(), error) &&
         (f.mask.empty() || EncodePng16(f.mask.data(), w, h, &c.mask(), error));
}

msg::RobotState RobotStateOf(const world::World& w, const std::string& robot, const std::string& episode,
                             uint64_t last_frame_seq) {
  msg::RobotState s;
  s.robot_id(robot);
  s.episode_id(episode);
  s.stamp(dds::NowTime());
  s.world_T_base(dds::ToMsg(w.EstimatedBasePose()));
  s.world_T_camera(dds::ToMsg(w.EstimatedCameraPose(w.state().robot)));
  s.last_frame_seq(last_frame_seq);
  s.held_object(w.state().held >= 0 ? w.home().objects[w.state().held].id : "");
  const int room = w.home().RoomAt(w.state().robot.xy);
  s.room_id(room >= 0 ? w.home().rooms[room].id : "");
  s.odometry_m(w.state().odometry_m);
  s.sim_steps(w.state().steps);
  return s;
}

msg::GroundTruth GroundTruthOf(const SimSource& sim, const std::string& robot, const std::string& episode,
                               uint64_t last_frame_seq, const std::vector<Eigen::Vector2d>& route) {
  const auto& w = sim.world();
  msg::GroundTruth g;
  g.robot_id(robot);
  g.episode_id(episode);
  g.stamp(dds::NowTime());
  g.frame_seq(last_frame_seq);
  g.true_world_T_base(dds::ToMsg(w.BasePose()));
  g.true_world_T_camera(dds::ToMsg(w.CameraPose()));
  for (size_t o = 0; o < w.home().objects.size(); ++o) {
    const auto& pl = w.state().placements[o];
    msg::ObjectState os;
    os.id(w.home().objects[o].id);
    os.type(w.home().objects[o].type);
    os.position(dds::ToMsg(w.ObjectPosition(static_cast<int>(o))));
    os.parent_id(pl.furniture >= 0 ? w.home().furniture[pl.furniture].id : (pl.relation == world::Relation::kHeld ? "hand" : ""));
    os.relation(pl.relation == world::Relation::kOn ? msg::REL_ON : pl.relation == world::Relation::kIn ? msg::REL_IN : msg::REL_HELD);
    g.objects().push_back(os);
  }
  for (int o : sim.observed_objects()) g.observed_ids().push_back(w.home().objects[o].id);
  for (int o : sim.last_visible()) g.visible_ids().push_back(w.home().objects[o].id);
  g.route().reserve(route.size());
  for (const auto& p : route) g.route().push_back(dds::ToMsg(Eigen::Vector3d(p.x(), p.y(), 0.0)));
  return g;
}

msg::StaticMap StaticMapOf(const world::World& w, const std::string& robot, const std::string& episode) {
  const auto& home = w.home();
  msg::StaticMap m;
  m.robot_id(robot);
  m.episode_id(episode);
  m.home_id(home.id);
  m.home_seed(home.seed);
  for (const auto& r : home.rooms) {
    msg::Room mr;
    mr.id(r.id);
    mr.type(ToMsg(r.type));
    mr.min(V2(r.box.min()));
    mr.max(V2(r.box.max()));
    m.rooms().push_back(mr);
  }
  for (const auto& d : home.doors) {
    msg::Door md;
    md.id(d.id);
    md.room_a(home.rooms[d.room_a].id);
    md.room_b(home.rooms[d.room_b].id);
    md.center(V2(d.center));
    md.width_m(d.width);
    m.doors().push_back(md);
  }
  for (size_t i = 0; i < home.furniture.size(); ++i) {
    const auto& f = home.furniture[i];
    msg::Furniture mf;
    mf.id(f.id);
    mf.type(f.type);
    mf.room_id(home.rooms[f.room].id);
    mf.center(dds::ToMsg(Eigen::Vector3d(f.box.center())));
    mf.size(dds::ToMsg(Eigen::Vector3d(f.box.sizes())));
    mf.yaw(f.yaw);
    mf.receptacle(true);
    mf.openable(f.openable);
    mf.is_open(w.state().open[i]);
    m.furniture().push_back(mf);
  }
  msg::OccupancyGrid g;
  g.resolution_m(home.grid.resolution());
  g.origin(V2(home.grid.origin()));
  g.width(home.grid.width());
  g.height(home.grid.height());
  g.cells().reserve(home.grid.cells().size());
  for (uint8_t c : home.grid.cells()) g.cells().push_back(c ? 100 : 0);
  m.grid(g);
  return m;
}

msg::RobotState CameraRobotStateOf(const Eigen::Isometry3d& world_T_camera, const std::string& robot,
                                   const std::string& episode, uint64_t last_frame_seq) {
  const Eigen::Vector3d forward = world_T_camera.linear().col(2);
  const double yaw = std::hypot(forward.x(), forward.y()) > 1e-6 ? std::atan2(forward.y(), forward.x()) : 0.0;
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  base.translation() = Eigen::Vector3d(world_T_camera.translation().x(), world_T_camera.translation().y(), 0);
  msg::RobotState s;
  s.robot_id(robot);
  s.episode_id(episode);
  s.stamp(dds::NowTime());
  s.world_T_camera(dds::ToMsg(world_T_camera));
  s.world_T_base(dds::ToMsg(base));
  s.last_frame_seq(last_frame_seq);
  return s;
}

bool CallsOf(const msg::Action& a, std::vector<world::SkillCall>* calls, std::string* malformed) {
  calls->clear();
  for (const auto& c : a.calls()) {
    world::Skill s;
    if (!ToWorld(c.skill(), &s)) {
      *malformed = "unknown skill value " + std::to_string(static_cast<int>(c.skill()));
      return false;
    }
    world::SkillCall call{s, c.args(), std::nullopt};
    if (c.has_target_position()) {
      const auto& tp = c.target_position();
      if (!std::isfinite(tp.x()) || !std::isfinite(tp.y()) || !std::isfinite(tp.z())) {
        *malformed = "non-finite target position";
        return false;
      }
      call.target_position = dds::FromMsg(tp);
    }
    calls->push_back(call);
  }
  return true;
}

world::Task TaskOf(const msg::Task& t) {
  world::Task out;
  out.id = t.task_id();
  out.instruction = t.instruction();
  out.goals = dds::GoalsToWorld(t.goals());
  return out;
}

msg::ActionResult ResultOf(const StepReport& r, const std::string& robot, const std::string& episode,
                           const std::string& action_id, uint32_t sim_steps, uint64_t last_frame_seq) {
  msg::ActionResult res;
  res.robot_id(robot);
  res.episode_id(episode);
  res.action_id(action_id);
  res.success(r.success);
  res.calls_executed(r.calls_executed);
  res.failure_reason(r.failure_reason);
  res.cause(dds::ToMsg(r.cause));
  res.seen_instead(r.seen_instead);
  res.sim_steps(sim_steps);
  res.travel_m(r.travel_m);
  res.last_frame_seq(last_frame_seq);
  res.stamp(dds::NowTime());
  return res;
}

msg::StepFeedback StepFeedbackOf(const StepReport& r, const std::string& robot, const std::string& episode,
                                 const std::string& action_id) {
  msg::StepFeedback fb;
  fb.robot_id(robot);
  fb.episode_id(episode);
  fb.action_id(action_id);
  fb.target_reached(r.target_reached);
  fb.reason(r.target_reason);
  fb.stamp(dds::NowTime());
  return fb;
}

msg::TaskFeedback TaskFeedbackOf(const TaskReport& t, const std::string& robot, const std::string& episode,
                                 const std::string& task_id) {
  msg::TaskFeedback tf;
  tf.robot_id(robot);
  tf.episode_id(episode);
  tf.task_id(task_id);
  tf.success(t.known && t.evaluation.success);
  tf.percent_complete(t.evaluation.percent_complete);
  tf.sim_steps(t.sim_steps);
  tf.planning_cycles(t.planning_cycles);
  tf.rearrangements(t.rearrangements);
  tf.extraneous_actions(t.extraneous);
  tf.travel_m(t.travel_m);
  tf.stamp(dds::NowTime());
  return tf;
}

}  // namespace mnemo::camera_source
