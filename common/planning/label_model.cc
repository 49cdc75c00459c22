#include "planning/label_model.h"

#include <algorithm>
#include <cmath>

#include "mnemo/records/perception.pb.h"

namespace mnemo::planning {

void LabelModel::ObserveCheck(const std::string& label, bool gone) {
  Count& c = truths_[label];
  c.checked += 1;
  overall_checked_ += 1;
  if (gone) {
    c.gone += 1;
    overall_gone_ += 1;
  }
}

void LabelModel::ObserveTruth(const std::string& label, const std::string& category) {
  if (category.empty()) return;
  Count& c = truths_[label];
  c.truth[category] += 1;
  c.truth_total += 1;
}

std::optional<double> LabelModel::GoneRate(const std::string& label) const {
  if (overall_checked_ <= 0) return std::nullopt;
  double p = (overall_gone_ + options_.gone_prior_strength * options_.gone_prior) / (overall_checked_ + options_.gone_prior_strength);
  if (auto it = truths_.find(label); it != truths_.end()) {
    p = (it->second.gone + options_.gone_backoff_strength * p) / (it->second.checked + options_.gone_backoff_strength);
  }
  return std::clamp(p, 0.0, 1.0);
}

double LabelModel::TruthShare(const std::string& label, const std::string& category) const {
  const double self = category == label ? options_.truth_prior_strength : 0.0;
  const auto it = truths_.find(label);
  if (it == truths_.end() || it->second.truth_total <= 0) return category == label ? 1.0 : 0.0;
  const auto c = it->second.truth.find(category);
  const double n = c == it->second.truth.end() ? 0.0 : c->second;
  return (n + self) / (it->second.truth_total + options_.truth_prior_strength);
}

void LabelModel::ForEachTruth(const std::string& label, const std::function<void(const std::string&, double)>& f) const {
  f(label, TruthShare(label, label));
  const auto it = truths_.find(label);
  if (it == truths_.end()) return;
  for (const auto& [category, n] : it->second.truth) {
    if (category != label && n > 0) f(category, TruthShare(label, category));
  }
}

double LabelModel::truths() const {
  double n = 0;
  for (const auto& [label, c] : truths_) n += c.truth_total;
  return n;
}

void LabelModel::ToProto(records::PerceptionModel* out) const {
  out->set_format_version(1);
  out->set_gone_prior(options_.gone_prior);
  out->set_gone_prior_strength(options_.gone_prior_strength);
  out->set_gone_backoff_strength(options_.gone_backoff_strength);
  out->set_truth_prior_strength(options_.truth_prior_strength);
  for (const auto& [label, c] : truths_) {
    auto* l = out->add_labels();
    l->set_label(label);
    l->set_checked(c.checked);
    l->set_gone(c.gone);
    for (const auto& [category, n] : c.truth) {
      auto* t = l->add_truth();
      t->set_category(category);
      t->set_count(n);
    }
  }
}

bool LabelModel::FromProto(const records::PerceptionModel& in, std::string* error) {
  if (!(in.gone_prior() >= 0 && in.gone_prior() <= 1 && in.gone_prior_strength() > 0 && in.gone_backoff_strength() > 0 &&
        in.truth_prior_strength() > 0)) {
    *error = "perception model: gone_prior must be in [0, 1] and the label model's strengths positive";
    return false;
  }
  LabelModel m({in.gone_prior(), in.gone_prior_strength(), in.gone_backoff_strength(), in.truth_prior_strength()});
  for (const auto& l : in.labels()) {
    const auto bad = [&](const std::string& what) {
      *error = "perception model: label count for '" + l.label() + "' " + what;
      return false;
    };
    if (!(l.checked() >= 0 && l.gone() >= 0 && std::isfinite(l.checked() + l.gone()))) return bad("is negative or not finite");
    if (l.gone() > l.checked()) return bad("has more gone than checked");
    if (m.truths_.count(l.label())) return bad("appears twice");
    Count& c = m.truths_[l.label()];
    c.checked = l.checked();
    c.gone = l.gone();
    m.overall_checked_ += c.checked;
    m.overall_gone_ += c.gone;
    for (const auto& t : l.truth()) {
      if (!(t.count() >= 0 && std::isfinite(t.count())) || t.category().empty()) {
        return bad("has a truth count for '" + t.category() + "' that is negative, not finite or unnamed");
      }
      c.truth[t.category()] += t.count();
      c.truth_total += t.count();
    }
  }
  *this = std::move(m);
  return true;
}

}  // namespace mnemo::planning
