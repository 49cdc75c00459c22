#include "epm_dataset.h"

#include <cmath>
#include <map>

#include "core/failure_cause.h"
#include "core/ids.h"

namespace mnemo::memory {

LabelFeedback LabelFeedbackOf(const records::EpisodeRecord& r) {
  LabelFeedback f;
  for (const auto& s : r.steps()) {
    const int ran = static_cast<int>(s.calls_executed());
    for (int c = 0; c < s.calls_size(); ++c) {
      const auto& call = s.calls(c);
      uint32_t id = 0;
      if (call.skill() != "pick" || call.args_size() != 1 || !EntityIdOfName(call.args(0), &id)) continue;
      if (c < ran) {
        f.confirmed.insert(id);
        f.phantom.erase(id);
        f.relabel.erase(id);
        continue;
      }
      // The call that failed: only a pick that found nothing of its kind where the memory had it
      // is followed by a close look (camera_source's SimSource), whose report is typed.
      if (c > ran || !s.has_result() || s.executed()) break;
      if (s.failure_cause() != FailureCauseName(FailureCause::kNotFound)) break;
      if (s.seen_instead().empty()) {
        f.phantom.insert(id);
        f.relabel.erase(id);
      } else {
        f.relabel[id] = s.seen_instead();
        f.phantom.erase(id);
      }
      f.confirmed.erase(id);
      break;
    }
  }
  return f;
}

CorrectedOps CorrectOps(const std::vector<Op>& ops, const LabelFeedback& feedback) {
  CorrectedOps out;
  for (const Op& op : ops) {
    if (op.kind == OpKind::kNoUpdates) continue;
    const bool described = op.kind == OpKind::kAdd || op.kind == OpKind::kUpdate;
    if (described && feedback.phantom.count(op.id)) {
      ++out.dropped;
      continue;
    }
    Op o = op;
    const auto re = feedback.relabel.find(op.id);
    Description d;
    std::string why;
    if (described && re != feedback.relabel.end() && ParseDescription(op.description, &d, &why) && d.category != re->second) {
      d.category = re->second;
      o.description = FormatDescription(d);
      ++out.relabelled;
    }
    out.ops.push_back(std::move(o));
  }
  return out;
}

std::vector<Op> ExpressibleOps(const std::vector<Op>& ops, const std::vector<Eigen::Vector3d>& positions, const FrameView& frame,
                               int* inexpressible) {
  std::vector<Op> out;
  std::map<uint32_t, size_t> described;  // entity id -> its op in `out`
  for (size_t i = 0; i < ops.size(); ++i) {
    Op op = ops[i];
    if (op.kind == OpKind::kNoUpdates) continue;
    if (op.kind == OpKind::kRemove) {
      described.erase(op.id);
      out.push_back(op);
      continue;
    }
    const auto seen = described.find(op.id);
    if (seen != described.end()) {
      Op& first = out[seen->second];
      first.description = op.description;
      if (first.u < 0 && op.u >= 0) first.u = op.u, first.v = op.v;
      continue;
    }
    described[op.id] = out.size();
    out.push_back(std::move(op));
  }
  std::vector<Op> kept;
  const Eigen::Isometry3d camera_T_world = frame.world_T_camera.inverse();
  for (Op& op : out) {
    if (op.kind != OpKind::kRemove && op.u < 0) {
      // The op's entity where the memory has it after the frame (its last op's position, world
      // frame), in the camera's frame: where the model would point.
      Eigen::Vector3d c = Eigen::Vector3d::Constant(std::nan(""));
      for (size_t i = 0; i < ops.size() && i < positions.size(); ++i) {
        if (ops[i].id == op.id && ops[i].kind != OpKind::kRemove) c = camera_T_world * positions[i];
      }
      const double u = frame.fx * c.x() / c.z() + frame.cx, v = frame.fy * c.y() / c.z() + frame.cy;
      if (!(c.z() > 0) || !(u >= 0 && u < frame.width && v >= 0 && v < frame.height)) {
        ++*inexpressible;
        continue;
      }
      op.u = static_cast<int>(u);
      op.v = static_cast<int>(v);
    }
    kept.push_back(std::move(op));
  }
  return kept;
}

}  // namespace mnemo::memory
