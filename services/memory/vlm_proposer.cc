#include "vlm_proposer.h"

#include <cmath>
#include <cctype>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/text.h"

namespace mnemo::memory {
namespace {

constexpr const char* kSystem =
    "You maintain the memory of a home robot: a list of entities, each with an id, a name, a 3D centroid (world "
    "frame, metres) and a description \"<category>[, <state>][, on|in <entity name>]\" (state: open, closed or held). "
    "Given the robot's camera image, its pose and the memory, answer with the operations that bring the memory up "
    "to date, one per line:\n"
    "Add (u,v):<description>      an object not yet in memory\n"
    "Update <id> (u,v):<description>   an entity that moved, changed state or was mislabelled\n"
    "Remove <id>      an entity that should be visible here but is not there\n"
    "or \"No updates\" alone. (u,v) is the pixel (column, row) of the object's centre in this image. "
    "Answer with the operations only.";

std::string Fmt(const char* f, double a, double b, double c) {
  char buf[96];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

std::string StripFences(const std::string& reply) {
  std::string s = Trim(reply);
  if (s.rfind("```", 0) == 0) {
    const size_t nl = s.find('\n');
    s = nl == std::string::npos ? "" : s.substr(nl + 1);
    if (s.size() >= 3 && s.compare(s.size() - 3, 3, "```") == 0) s.resize(s.size() - 3);
    s = Trim(s);
  }
  return s;
}

}  // namespace

std::string VlmProposer::MemoryText(const Memory& memory) {
  std::string out;
  for (const auto& [id, e] : memory.entities()) {
    if (!out.empty()) out += "\n";
    out += std::to_string(id) + ": " + e.name + Fmt(" (%.2f, %.2f, %.2f): ", e.centroid.x(), e.centroid.y(), e.centroid.z()) +
           FormatDescription(e.description());
  }
  return out.empty() ? "(empty)" : out;
}

llm::Request VlmProposer::BuildRequest(const Memory& memory, const FrameView& frame, const std::string& jpeg,
                                       const std::vector<DetectionView>& detections) const {
  const Eigen::Vector3d p = frame.world_T_camera.translation();
  // The optical axis (camera z) in the world: where the robot looks.
  const Eigen::Vector3d axis = frame.world_T_camera.linear().col(2);
  std::string text = "Image: " + std::to_string(frame.width) + "x" + std::to_string(frame.height) + " pixels.\n";
  text += "Camera pose: position" + Fmt(" (%.2f, %.2f, %.2f)", p.x(), p.y(), p.z()) + ", looking along" +
          Fmt(" (%.2f, %.2f, %.2f)", axis.x(), axis.y(), axis.z()) + ".\n";
  if (options_.send_detections) {
    text += "Detections:";
    if (detections.empty()) text += " none";
    for (const auto& d : detections) {
      text += "\n- " + d.label + " box (" + std::to_string(d.u_min) + "," + std::to_string(d.v_min) + ")-(" + std::to_string(d.u_max) +
              "," + std::to_string(d.v_max) + ")";
    }
    text += "\n";
  }
  text += "Memory:\n" + MemoryText(memory) + "\nOperations:";
  llm::Request r;
  r.messages.push_back(llm::Message::Text("system", kSystem));
  llm::Message user{"user", {}};
  if (!jpeg.empty()) user.parts.push_back({"", jpeg});
  user.parts.push_back({text, ""});
  r.messages.push_back(std::move(user));
  return r;
}

void VlmProposer::Refine(Memory* memory, const FrameView& frame, const Op& op) const {
  const Entity* e = memory->Find(op.id);
  if (!e || e->is_static || op.u < 0 || op.v < 0) return;
  const double z0 = frame.DepthAt(op.u, op.v);
  std::vector<PointObservation> points;
  const int r = options_.refine_radius_px;
  for (int v = std::max(0, op.v - r); v <= std::min(frame.height - 1, op.v + r); v += 2) {
    for (int u = std::max(0, op.u - r); u <= std::min(frame.width - 1, op.u + r); u += 2) {
      const double z = frame.DepthAt(u, v);
      if (!(z > 0) || std::abs(z - z0) > options_.refine_depth_gate_m) continue;
      if (auto p = frame.Unproject(u, v)) points.push_back({*p, options_.sigma_a_m + options_.sigma_b_per_m * z * z});
    }
  }
  if (points.size() < 3) return;
  const RefineSummary s = RefineCentroid(points, options_.refine_options);
  if (s.usable) memory->SetCentroid(op.id, s.centroid);
}

VlmResult VlmProposer::ProcessFrame(Memory* memory, const FrameView& frame, const uint8_t* rgb,
                                    const std::vector<DetectionView>& detections, FrameReport* report) {
  VlmResult out;
  *report = {};
  if (!rgb || frames_++ % static_cast<uint64_t>(std::max(1, options_.every_frames)) != 0) return out;
  out.asked = true;
  cv::Mat image(frame.height, frame.width, CV_8UC3, const_cast<uint8_t*>(rgb)), bgr;
  cv::cvtColor(image, bgr, cv::COLOR_RGB2BGR);
  std::vector<uint8_t> jpeg;
  cv::imencode(".jpg", bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, options_.jpeg_quality});
  const llm::Reply reply = client_->Complete(BuildRequest(*memory, frame, std::string(jpeg.begin(), jpeg.end()), detections));
  if (!reply.ok) {
    out.endpoint_failed = true;
    out.error = reply.error;
    return out;
  }
  out.reply = reply.content;
  std::vector<Op> ops;
  std::string why;
  if (!ParseOps(StripFences(reply.content), &ops, &why) || !memory->Apply(&ops, frame, &why)) {
    out.rejected = true;
    out.error = why;
    return out;  // both leave the memory as it was
  }
  for (const auto& op : ops) {
    if (options_.refine_centroids && (op.kind == OpKind::kAdd || op.kind == OpKind::kUpdate)) Refine(memory, frame, op);
  }
  report->ops = std::move(ops);
  return out;
}

}  // namespace mnemo::memory
