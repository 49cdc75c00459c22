#include "ros2/tf_buffer.h"

#include <cmath>
#include <vector>

namespace mnemo::ros2 {

bool TfBuffer::Add(const std::string& parent, const std::string& child, int64_t stamp_ns,
                   const Eigen::Isometry3d& parent_T_child, bool is_static, std::string* why) {
  if (parent.empty() || child.empty() || parent == child) {
    *why = "transform '" + parent + "' -> '" + child + "' needs two different frames";
    return false;
  }
  if (!parent_T_child.matrix().allFinite()) {
    *why = "transform '" + parent + "' -> '" + child + "' is not finite";
    return false;
  }
  const Eigen::Matrix3d r = parent_T_child.linear();
  if ((r * r.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-3) {
    *why = "transform '" + parent + "' -> '" + child + "' has no unit quaternion";
    return false;
  }
  // A frame whose chain up reaches `child` cannot become its parent: that would be a loop.
  for (std::string f = parent; !f.empty();) {
    if (f == child) {
      *why = "transform '" + parent + "' -> '" + child + "' would close a loop";
      return false;
    }
    auto it = links_.find(f);
    f = it == links_.end() ? "" : it->second.parent;
  }
  Link& link = links_[child];
  if (link.parent != parent || link.is_static != is_static) {
    link = Link{parent, is_static, {}};  // re-parented: the old history is of another tree
  }
  if (is_static) {
    link.samples.assign(1, Sample{0, parent_T_child});
    return true;
  }
  // In stamp order; a sample out of order goes to its place, a repeat replaces.
  auto it = link.samples.end();
  while (it != link.samples.begin() && std::prev(it)->stamp_ns > stamp_ns) --it;
  if (it != link.samples.begin() && std::prev(it)->stamp_ns == stamp_ns) {
    std::prev(it)->parent_T_child = parent_T_child;
  } else {
    link.samples.insert(it, Sample{stamp_ns, parent_T_child});
  }
  while (link.samples.size() > 1 && link.samples.back().stamp_ns - link.samples.front().stamp_ns > cache_ns_) {
    link.samples.pop_front();
  }
  return true;
}

bool TfBuffer::At(const std::string& child, const Link& link, int64_t stamp_ns, Eigen::Isometry3d* out,
                  std::string* why) const {
  if (link.is_static) {
    *out = link.samples.front().parent_T_child;
    return true;
  }
  const auto& s = link.samples;
  if (s.empty() || stamp_ns < s.front().stamp_ns || stamp_ns > s.back().stamp_ns) {
    *why = "no transform '" + link.parent + "' -> '" + child + "' at t=" + std::to_string(stamp_ns * 1e-9) + " s" +
           (s.empty() ? "" : " (it has " + std::to_string(s.front().stamp_ns * 1e-9) + " to " +
                                 std::to_string(s.back().stamp_ns * 1e-9) + " s)");
    return false;
  }
  size_t i = 0;
  while (s[i].stamp_ns < stamp_ns) ++i;  // s[i] is the first at or after the time
  if (s[i].stamp_ns == stamp_ns) {
    *out = s[i].parent_T_child;
    return true;
  }
  const Sample& a = s[i - 1];
  const Sample& b = s[i];
  const double w = static_cast<double>(stamp_ns - a.stamp_ns) / static_cast<double>(b.stamp_ns - a.stamp_ns);
  const Eigen::Quaterniond qa(a.parent_T_child.linear()), qb(b.parent_T_child.linear());
  *out = Eigen::Isometry3d::Identity();
  out->linear() = qa.slerp(w, qb).toRotationMatrix();
  out->translation() = (1 - w) * a.parent_T_child.translation() + w * b.parent_T_child.translation();
  return true;
}

bool TfBuffer::Lookup(const std::string& target, const std::string& source, int64_t stamp_ns,
                      Eigen::Isometry3d* target_T_source, std::string* why) const {
  // Each frame's chain up to its root: frame, parent, grandparent, ...
  auto chain = [&](const std::string& frame) {
    std::vector<std::string> c{frame};
    for (auto it = links_.find(frame); it != links_.end(); it = links_.find(it->second.parent)) c.push_back(it->second.parent);
    return c;
  };
  auto known = [&](const std::string& f) {
    if (links_.count(f)) return true;
    for (const auto& [child, link] : links_) {
      if (link.parent == f) return true;
    }
    return false;
  };
  for (const std::string* f : {&target, &source}) {
    if (!known(*f)) {
      *why = "unknown frame '" + *f + "'";
      return false;
    }
  }
  const auto up_source = chain(source), up_target = chain(target);
  // The common ancestor: the first of the source's chain that is in the target's.
  size_t si = 0, ti = 0;
  bool found = false;
  for (si = 0; si < up_source.size() && !found; ++si) {
    for (ti = 0; ti < up_target.size(); ++ti) {
      if (up_source[si] == up_target[ti]) {
        found = true;
        break;
      }
    }
  }
  if (!found) {
    *why = "frames '" + target + "' and '" + source + "' are not in one tree (roots '" + up_target.back() + "' and '" +
           up_source.back() + "')";
    return false;
  }
  --si;  // the loop stepped past it
  // ancestor_T_frame by composing the links from the ancestor down.
  auto compose = [&](const std::vector<std::string>& up, size_t n, Eigen::Isometry3d* out) {
    *out = Eigen::Isometry3d::Identity();
    for (size_t k = n; k-- > 0;) {
      Eigen::Isometry3d t;
      if (!At(up[k], links_.at(up[k]), stamp_ns, &t, why)) return false;
      *out = *out * t;
    }
    return true;
  };
  Eigen::Isometry3d ancestor_T_source, ancestor_T_target;
  if (!compose(up_source, si, &ancestor_T_source) || !compose(up_target, ti, &ancestor_T_target)) return false;
  *target_T_source = ancestor_T_target.inverse() * ancestor_T_source;
  return true;
}

}  // namespace mnemo::ros2
