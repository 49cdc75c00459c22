#include "planning/likelihood.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include <google/protobuf/text_format.h>

#include "core/text_file.h"
#include "mnemo/records/likelihood.pb.h"

namespace mnemo::planning {

void LearnedLikelihood::Observe(const std::string& room, const std::string& rec, const std::string& obj, bool found) {
  for (const Key& k : {Key{room, rec, obj}, Key{"", rec, obj}, Key{"", "", obj}}) {
    auto& c = counts_[k];
    c.searched += 1;
    c.found += found ? 1 : 0;
  }
  for (Count* c : {&richness_[rec], &overall_}) {
    c->searched += 1;
    c->found += found ? 1 : 0;
  }
}

void LearnedLikelihood::ObserveInstances(const std::string& object_type, double instances) {
  auto& c = instances_[object_type];
  c.tasks += 1;
  c.instances += instances;
}

std::optional<double> LearnedLikelihood::ExpectedInstances(const std::string& object_type) const {
  Instances all;
  for (const auto& [type, c] : instances_) {
    all.tasks += c.tasks;
    all.instances += c.instances;
  }
  if (all.tasks <= 0) return std::nullopt;
  const double mean = all.instances / all.tasks;
  auto it = instances_.find(object_type);
  const Instances c = it == instances_.end() ? Instances{} : it->second;
  const double k = options_.instance_prior_tasks;
  return (c.instances + k * mean) / (c.tasks + k);
}

void LearnedLikelihood::DeriveRichness() {
  richness_.clear();
  overall_ = {};
  for (const auto& [key, c] : counts_) {
    if (!std::get<0>(key).empty() || std::get<1>(key).empty()) continue;  // the (receptacle, object) level
    auto& r = richness_[std::get<1>(key)];
    r.found += c.found;
    r.searched += c.searched;
    overall_.found += c.found;
    overall_.searched += c.searched;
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
  // A receptacle type's richness, over every object type: how much more (or less) than the
  // average receptacle it holds. It scales the object's rate before the receptacle-level counts
  // of this very object type refine it, so what one object type's searches taught (counter tops
  // hold things, toilets do not) carries over to types seen rarely.
  if (options_.richness_strength > 0 && overall_.searched > 0 && overall_.found > 0) {
    const double g = overall_.found / overall_.searched;
    auto it = richness_.find(rec);
    const Count r = it == richness_.end() ? Count{} : it->second;
    const double rate = (r.found + options_.richness_strength * g) / (r.searched + options_.richness_strength);
    p = std::min(0.95, p * rate / g);
  }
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
  out->set_richness_strength(options_.richness_strength);
  out->set_instance_prior_tasks(options_.instance_prior_tasks);
  for (const auto& [type, c] : instances_) {
    auto* pi = out->add_instances();
    pi->set_object_type(type);
    pi->set_tasks(c.tasks);
    pi->set_instances(c.instances);
  }
  if (miss_.looks() > 0 || !labels_.empty()) {
    miss_.ToProto(out->mutable_perception());
    labels_.ToProto(out->mutable_perception());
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
  std::map<std::string, Instances> instances;
  for (const auto& c : in.instances()) {
    if (!(c.tasks() > 0 && c.instances() >= c.tasks() && std::isfinite(c.instances()))) {
      *error = "instance count for " + c.object_type() + " is inconsistent (a task's home holds at least one)";
      return false;
    }
    instances[c.object_type()] = {c.tasks(), c.instances()};
  }
  if (!(in.backoff_strength() > 0 && in.prior_searched() > 0 && in.prior_found() >= 0 && in.richness_strength() >= 0 &&
        in.instance_prior_tasks() > 0)) {
    *error = "likelihood model smoothing parameters must be positive";
    return false;
  }
  MissModel miss;
  LabelModel labels;
  if (in.has_perception() && (!miss.FromProto(in.perception(), error) || !labels.FromProto(in.perception(), error))) return false;
  options_.backoff_strength = in.backoff_strength();
  options_.prior_found = in.prior_found();
  options_.prior_searched = in.prior_searched();
  options_.richness_strength = in.richness_strength();
  options_.instance_prior_tasks = in.instance_prior_tasks();
  counts_ = std::move(counts);
  instances_ = std::move(instances);
  miss_ = std::move(miss);
  labels_ = std::move(labels);
  DeriveRichness();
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

bool LoadPolicyText(const std::string& path, records::LikelihoodModel* model, LearnedLikelihood* learned, std::string* error) {
  std::ifstream in(path);
  if (!in) {
    *error = "cannot open '" + path + "'";
    return false;
  }
  std::stringstream buf;
  buf << in.rdbuf();
  std::string why = "does not parse";
  if (!google::protobuf::TextFormat::ParseFromString(buf.str(), model) || !learned->FromProto(*model, &why)) {
    *error = path + ": not a LikelihoodModel (" + why + ")";
    return false;
  }
  return true;
}

}  // namespace mnemo::planning
