#include "planning/likelihood.h"

#include <cmath>
#include <sstream>

#include "core/text_file.h"
#include "mnemo/records/likelihood.pb.h"

namespace mnemo::planning {

void LearnedLikelihood::Observe(const std::string& room, const std::string& rec, const std::string& obj, bool found) {
  for (const Key& k : {Key{room, rec, obj}, Key{"", rec, obj}, Key{"", "", obj}}) {
    auto& c = counts_[k];
    c.searched += 1;
    c.found += found ? 1 : 0;
  }
}

double LearnedLikelihood::P(const std::string& room, const std::string& rec, const std::string& obj) const {
  auto get = [&](const Key& k) {
    auto it = counts_.find(k);
    return it == counts_.end() ? Count{} : it->second;
  };
  const double k = options_.backoff_strength;
  const Count c0 = get({"", "", obj});
  double p = (c0.found + options_.prior_found) / (c0.searched + options_.prior_searched);
  const Count c1 = get({"", rec, obj});
  p = (c1.found + k * p) / (c1.searched + k);
  const Count c2 = get({room, rec, obj});
  p = (c2.found + k * p) / (c2.searched + k);
  return std::min(1.0, std::max(0.0, p));
}

void LearnedLikelihood::ToProto(records::LikelihoodModel* out) const {
  out->set_format_version(1);
  out->set_backoff_strength(options_.backoff_strength);
  out->set_prior_found(options_.prior_found);
  out->set_prior_searched(options_.prior_searched);
  for (const auto& [key, c] : counts_) {
    auto* pc = out->add_counts();
    pc->set_room_type(std::get<0>(key));
    pc->set_receptacle_type(std::get<1>(key));
    pc->set_object_type(std::get<2>(key));
    pc->set_found(c.found);
    pc->set_searched(c.searched);
  }
}

bool LearnedLikelihood::FromProto(const records::LikelihoodModel& in, std::string* error) {
  if (in.format_version() != 1) {
    *error = "likelihood model format version " + std::to_string(in.format_version()) + " is not supported";
    return false;
  }
  std::map<Key, Count> counts;
  for (const auto& c : in.counts()) {
    if (!(c.found() >= 0 && c.searched() >= c.found() && std::isfinite(c.searched()))) {
      *error = "likelihood count for " + c.object_type() + " is inconsistent (found > searched or negative)";
      return false;
    }
    counts[{c.room_type(), c.receptacle_type(), c.object_type()}] = {c.found(), c.searched()};
  }
  if (!(in.backoff_strength() > 0 && in.prior_searched() > 0 && in.prior_found() >= 0)) {
    *error = "likelihood model smoothing parameters must be positive";
    return false;
  }
  options_ = {in.backoff_strength(), in.prior_found(), in.prior_searched()};
  counts_ = std::move(counts);
  return true;
}

std::unique_ptr<TableLikelihood> TableLikelihood::Load(const std::string& path, double default_p, std::string* error) {
  auto t = std::make_unique<TableLikelihood>();
  t->default_p_ = default_p;
  const bool ok = ForEachDataLine(path, [&](const std::string& line, std::string* why) {
    std::istringstream ss(line);
    std::string rec, obj, extra;
    double p;
    if (!(ss >> rec >> obj >> p) || (ss >> extra) || !(p >= 0 && p <= 1)) {
      *why = "expected 'ReceptacleType ObjectType p' with p in [0, 1]";
      return false;
    }
    t->p_[{rec, obj}] = p;
    return true;
  }, error);
  return ok ? std::move(t) : nullptr;
}

double TableLikelihood::P(const std::string&, const std::string& rec, const std::string& obj) const {
  auto it = p_.find({rec, obj});
  return it == p_.end() ? default_p_ : it->second;
}

}  // namespace mnemo::planning
