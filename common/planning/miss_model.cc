#include "planning/miss_model.h"

#include <algorithm>
#include <cmath>

#include "mnemo/records/perception.pb.h"

namespace mnemo::planning {

void MissModel::ObserveLook(const std::string& receptacle_type, int seen, int found) {
  for (Count* c : {&overall_, &by_type_[receptacle_type]}) {
    c->looks += 1;
    c->seen += std::max(0, seen);
    c->found += std::max(0, found);
  }
}

std::optional<double> MissModel::Rate(const std::string& receptacle_type) const {
  if (overall_.looks <= 0) return std::nullopt;
  double m = (overall_.found + options_.prior_strength * options_.prior) / (overall_.seen + options_.prior_strength);
  if (auto it = by_type_.find(receptacle_type); it != by_type_.end()) {
    const Count& c = it->second;
    m = (c.found + options_.backoff_strength * m) / (c.seen + options_.backoff_strength);
  }
  return std::clamp(m, 0.0, 1.0);
}

void MissModel::ToProto(records::PerceptionModel* out) const {
  out->set_format_version(1);
  out->set_miss_prior(options_.prior);
  out->set_miss_prior_strength(options_.prior_strength);
  out->set_miss_backoff_strength(options_.backoff_strength);
  auto add = [&](const std::string& type, const Count& c) {
    auto* m = out->add_miss();
    m->set_receptacle_type(type);
    m->set_looks(c.looks);
    m->set_seen(c.seen);
    m->set_found(c.found);
  };
  if (overall_.looks > 0) add("", overall_);
  for (const auto& [type, c] : by_type_) add(type, c);
}

bool MissModel::FromProto(const records::PerceptionModel& in, std::string* error) {
  if (in.format_version() != 1) {
    *error = "perception model format version " + std::to_string(in.format_version()) + " is not supported";
    return false;
  }
  if (!(in.miss_prior() >= 0 && in.miss_prior() <= 1 && in.miss_prior_strength() > 0 && in.miss_backoff_strength() > 0)) {
    *error = "perception model: miss_prior must be in [0, 1] and its strengths positive";
    return false;
  }
  Count overall;
  std::map<std::string, Count> by_type;
  for (const auto& m : in.miss()) {
    if (!(m.looks() >= 0 && m.seen() >= 0 && m.found() >= 0 && std::isfinite(m.looks() + m.seen() + m.found()))) {
      *error = "perception model: miss count for '" + m.receptacle_type() + "' is negative or not finite";
      return false;
    }
    Count& c = m.receptacle_type().empty() ? overall : by_type[m.receptacle_type()];
    c = {m.looks(), m.seen(), m.found()};
  }
  options_ = {in.miss_prior(), in.miss_prior_strength(), in.miss_backoff_strength()};
  overall_ = overall;
  by_type_ = std::move(by_type);
  return true;
}

}  // namespace mnemo::planning
