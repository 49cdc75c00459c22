#pragma once
// Pure conversions between camera_source's core (the simulator, its frames) and its messages:
// what a frame, the robot's state, the judge's truth and the static map say on the wire. No DDS
// entities: core types in, messages out.
#include <string>

#include "mnemo/msg/feedbackPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/sensorPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "sim_source.h"

namespace mnemo::camera_source {

/// The skill a call names, in the world's terms; false for one the world has no name for.
bool ToWorld(msg::Skill s, world::Skill* out);

msg::CameraIntrinsics IntrinsicsOf(const SimFrame& f);
/// When the frame was taken (a real camera's stamp, the time its pose is for), else now.
msg::Time StampOf(const SimFrame& f);
/// The raw frame into `m`, whose buffers are reused (a 640x480 frame is 1.2 MB): rgb8, 16UC1
/// depth in mm (little-endian hosts), the detector's mask, at most 128 detections (the IDL bound).
void FillFrame(const SimFrame& f, const std::string& robot, const std::string& episode, const msg::Time& stamp,
               const msg::CameraIntrinsics& k, msg::Frame* m);
/// The frame as JPEG colour and PNG depth and mask (remote viewers, recordings); false with
/// `error` when an image does not encode.
bool CompressFrame(const SimFrame& f, const std::string& robot, const std::string& episode, const msg::Time& stamp,
                   const msg::CameraIntrinsics& k, int jpeg_quality, msg::CompressedFrame* c, std::string* error);
/// What the robot believes of itself (the localisation estimate; the truth goes to ground truth).
msg::RobotState RobotStateOf(const world::World& w, const std::string& robot, const std::string& episode,
                             uint64_t last_frame_seq);
/// The state of a robot that is a camera alone (a recording, a ROS 2 driver): it has no base, so
/// its footprint stands in, the camera's position on the floor (z = 0) turned to where it looks
/// (its optical z axis in the floor plane), which is what the memory and planner take from a base.
msg::RobotState CameraRobotStateOf(const Eigen::Isometry3d& world_T_camera, const std::string& robot,
                                   const std::string& episode, uint64_t last_frame_seq);
/// The judge's truth: true poses, every object's place, what was seen (privileged: never a
/// model's input). `route`: the floor path driven since the previous sample (world frame, m).
msg::GroundTruth GroundTruthOf(const SimSource& sim, const std::string& robot, const std::string& episode,
                               uint64_t last_frame_seq, const std::vector<Eigen::Vector2d>& route = {});
/// The home's static map M^0: rooms, doors, furniture (open or not now), the occupancy grid.
msg::StaticMap StaticMapOf(const world::World& w, const std::string& robot, const std::string& episode);

/// The world's calls of action `a`; false with `malformed` saying why (an unknown skill, a
/// target position that is not finite) when the action cannot be executed as sent.
bool CallsOf(const msg::Action& a, std::vector<world::SkillCall>* calls, std::string* malformed);
/// The world's task of a task message (its goals may be empty: the caller refuses such a task).
world::Task TaskOf(const msg::Task& t);

/// What the robot reports of action `action_id` (its step `r`) and the judge of its target.
msg::ActionResult ResultOf(const StepReport& r, const std::string& robot, const std::string& episode,
                           const std::string& action_id, uint32_t sim_steps, uint64_t last_frame_seq);
msg::StepFeedback StepFeedbackOf(const StepReport& r, const std::string& robot, const std::string& episode,
                                 const std::string& action_id);
/// The judge's verdict on the episode's task.
msg::TaskFeedback TaskFeedbackOf(const TaskReport& t, const std::string& robot, const std::string& episode,
                                 const std::string& task_id);

}  // namespace mnemo::camera_source
