#include "ros2/mirrors.h"

#include "ros2/names.h"

namespace mnemo::ros2 {
namespace {

using namespace dds::topics;

template <class W>
bool Make(dds::Participant& p, const dds::TopicSpec& spec, std::unique_ptr<W>* out, std::string* error) {
  *out = W::Create(p, spec, error);
  return *out != nullptr;
}

// Writes when a reader is matched; counts what was written under "ros2/<ROS topic>".
template <class W, class Fill>
void Publish(W* writer, const dds::TopicSpec& spec, Counters* counters, typename W::Message* msg, Fill fill) {
  if (!writer || writer->matched() == 0) return;
  fill(msg);
  if (writer->Write(*msg)) {
    counters->Add("ros2/" + RosTopicName(spec.name));
  } else {
    counters->Add("ros2/" + RosTopicName(spec.name) + "/not_written");
  }
}

}  // namespace

std::unique_ptr<FrameMirror> FrameMirror::Create(dds::Participant& participant, const std::string& robot_id,
                                                 const Options& options, Counters* counters, std::string* error) {
  std::unique_ptr<FrameMirror> m(new FrameMirror());
  m->options_ = options;
  m->ids_ = CameraFramesOf(robot_id);
  m->counters_ = counters;
  if (!Make(participant, kRosDetections2D, &m->detections_, error)) return nullptr;
  if (!options.camera) return m;
  if (!Make(participant, kRosColorImage, &m->color_, error) || !Make(participant, kRosColorInfo, &m->color_info_, error) ||
      !Make(participant, kRosDepthImage, &m->depth_, error) || !Make(participant, kRosDepthInfo, &m->depth_info_, error) ||
      !Make(participant, kRosTf, &m->tf_, error) || !Make(participant, kRosTfStatic, &m->tf_static_, error)) {
    return nullptr;
  }
  // Transient local: written once, kept for every /tf_static reader that comes later.
  StaticCameraTransform(m->ids_, &m->tf_msg_);
  if (!m->tf_static_->Write(m->tf_msg_)) {
    *error = "could not write the camera's static transform on /tf_static";
    return nullptr;
  }
  counters->Add("ros2//tf_static");
  return m;
}

bool FrameMirror::AnyReader() const {
  for (const dds::WriterBase* w : std::initializer_list<const dds::WriterBase*>{
           color_.get(), color_info_.get(), depth_.get(), depth_info_.get(), tf_.get(), detections_.get()}) {
    if (w && w->matched() > 0) return true;
  }
  return false;
}

void FrameMirror::OnFrame(const msg::Frame& f) {
  Publish(color_.get(), kRosColorImage, counters_, &image_, [&](RosImage* m) { ColorImage(f, ids_.optical, m); });
  Publish(depth_.get(), kRosDepthImage, counters_, &image_, [&](RosImage* m) { DepthImage(f, ids_.optical, m); });
  Publish(color_info_.get(), kRosColorInfo, counters_, &info_, [&](RosCameraInfo* m) { CameraInfo(f, ids_.optical, m); });
  Publish(depth_info_.get(), kRosDepthInfo, counters_, &info_, [&](RosCameraInfo* m) { CameraInfo(f, ids_.optical, m); });
  Publish(tf_.get(), kRosTf, counters_, &tf_msg_, [&](RosTfMessage* m) { CameraTransform(f, ids_, m); });
  Publish(detections_.get(), kRosDetections2D, counters_, &detections_msg_,
          [&](RosDetections* m) { FrameDetections(f, ids_.optical, m); });
}

std::unique_ptr<MemoryMirror> MemoryMirror::Create(dds::Participant& participant, Counters* counters, std::string* error) {
  std::unique_ptr<MemoryMirror> m(new MemoryMirror());
  m->counters_ = counters;
  if (!Make(participant, kRosMarkers, &m->markers_, error)) return nullptr;
  return m;
}

bool MemoryMirror::WaitForReaders(size_t count, std::chrono::milliseconds timeout) {
  return markers_ && markers_->WaitForMatched(count, timeout);
}

void MemoryMirror::OnState(const msg::MemoryState& s) {
  Publish(markers_.get(), kRosMarkers, counters_, &markers_msg_, [&](RosMarkers* m) { MemoryMarkers(s, m); });
}

std::unique_ptr<DetectionsMirror> DetectionsMirror::Create(dds::Participant& participant, Counters* counters,
                                                           std::string* error) {
  std::unique_ptr<DetectionsMirror> m(new DetectionsMirror());
  m->counters_ = counters;
  if (!Make(participant, kRosDetections2D, &m->writer_, error)) return nullptr;
  return m;
}

void DetectionsMirror::OnDetections(const msg::Detections& d) {
  // The detector's boxes are in its frame's colour image.
  const std::string frame = CameraFramesOf(d.robot_id().to_string()).optical;
  Publish(writer_.get(), kRosDetections2D, counters_, &msg_, [&](RosDetections* m) { DetectorDetections(d, frame, m); });
}

std::unique_ptr<DiagnosticsMirror> DiagnosticsMirror::Create(dds::Participant& participant, Counters* counters,
                                                             std::string* error) {
  std::unique_ptr<DiagnosticsMirror> m(new DiagnosticsMirror());
  m->counters_ = counters;
  if (!Make(participant, kRosDiagnostics, &m->writer_, error)) return nullptr;
  return m;
}

void DiagnosticsMirror::OnHealth(const msg::Health& h) {
  Publish(writer_.get(), kRosDiagnostics, counters_, &msg_, [&](RosDiagnostics* m) { HealthDiagnostics(h, m); });
}

}  // namespace mnemo::ros2
