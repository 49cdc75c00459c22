#include "step_model.h"

#include <algorithm>
#include <cmath>

#include <ceres/ceres.h>

#include "mnemo/records/step_model.pb.h"

namespace mnemo::planning {

const char* StepKindName(StepKind k) {
  switch (k) {
    case StepKind::kNone: return "";
    case StepKind::kSearch: return "search";
    case StepKind::kVerify: return "verify";
    case StepKind::kFetch: return "fetch";
    case StepKind::kDeliver: return "deliver";
    case StepKind::kFind: return "find";
    case StepKind::kDone: return "done";
    case StepKind::kLlm: return "llm";
  }
  return "";
}

std::ostream& operator<<(std::ostream& os, StepKind k) { return os << '"' << StepKindName(k) << '"'; }

std::vector<std::pair<std::string, double>> Encode(const StepFeatures& f) {
  std::vector<std::pair<std::string, double>> x = {{"bias", 1.0}};
  if (f.kind != StepKind::kFetch) x.push_back({std::string("kind:") + StepKindName(f.kind), 1.0});
  x.push_back({"log_distance", std::log1p(std::max(0.0, f.distance_m))});
  if (f.kind == StepKind::kSearch) return x;  // no object: the rest describes one
  x.push_back({"log_observations", std::log1p(std::max(0, f.observations))});
  x.push_back({"uncertainty", 1.0 - std::clamp(f.confidence, 0.0, 1.0)});  // 0 for a sure label
  if (f.retry) x.push_back({"retry", 1.0});
  if (f.looked) x.push_back({"looked", 1.0});
  if (f.inside) x.push_back({"inside", 1.0});
  x.push_back({"log_clutter", std::log1p(std::max(0, f.clutter))});
  if (!f.category.empty()) x.push_back({"category:" + f.category, 1.0});
  return x;
}

double StepSuccessModel::weight(const std::string& feature) const {
  const auto it = weights_.find(feature);
  return it == weights_.end() ? 0.0 : it->second;
}

double StepSuccessModel::P(const StepFeatures& f) const {
  double z = 0;
  for (const auto& [name, v] : Encode(f)) z += weight(name) * v;  // a feature never fitted weighs 0
  return 1.0 / (1.0 + std::exp(-z));
}

namespace {

using Row = std::vector<std::pair<int, double>>;

// log(1 + e^t) without overflow.
double Softplus(double t) { return std::max(t, 0.0) + std::log1p(std::exp(-std::abs(t))); }
double Sigmoid(double t) { return t >= 0 ? 1.0 / (1.0 + std::exp(-t)) : std::exp(t) / (1.0 + std::exp(t)); }

// The negative log posterior: logistic examples, Bradley-Terry pairs (their difference rows: the
// bias cancels), and a Gaussian prior on every weight but the bias.
class Objective final : public ceres::FirstOrderFunction {
 public:
  Objective(std::vector<Row> rows, std::vector<double> sign, std::vector<Row> diffs, double pair_weight,
            std::vector<double> precision)
      : rows_(std::move(rows)), sign_(std::move(sign)), diffs_(std::move(diffs)), pair_weight_(pair_weight),
        precision_(std::move(precision)), n_(static_cast<int>(precision_.size())) {}

  bool Evaluate(const double* w, double* cost, double* gradient) const override {
    double c = 0;
    if (gradient) std::fill(gradient, gradient + n_, 0.0);
    auto term = [&](const Row& row, double s, double scale) {
      double z = 0;
      for (const auto& [i, v] : row) z += w[i] * v;
      c += scale * Softplus(-s * z);
      if (gradient) {
        const double dz = -s * scale * Sigmoid(-s * z);
        for (const auto& [i, v] : row) gradient[i] += dz * v;
      }
    };
    for (size_t k = 0; k < rows_.size(); ++k) term(rows_[k], sign_[k], 1.0);
    for (const auto& d : diffs_) term(d, 1.0, pair_weight_);
    for (int i = 0; i < n_; ++i) {
      c += 0.5 * precision_[i] * w[i] * w[i];
      if (gradient) gradient[i] += precision_[i] * w[i];
    }
    *cost = c;
    return std::isfinite(c);
  }
  int NumParameters() const override { return n_; }

 private:
  std::vector<Row> rows_;
  std::vector<double> sign_;
  std::vector<Row> diffs_;
  double pair_weight_;
  std::vector<double> precision_;
  int n_;
};

}  // namespace

StepSuccessModel StepSuccessModel::Fit(const std::vector<Example>& examples, const std::vector<Pair>& pairs,
                                       const FitOptions& options, FitReport* report) {
  StepSuccessModel m;
  if (report) *report = {};
  if (examples.empty() && pairs.empty()) return m;
  std::map<std::string, int> index = {{"bias", 0}};
  auto row = [&](const StepFeatures& f) {
    Row r;
    for (const auto& [name, v] : Encode(f)) r.push_back({index.emplace(name, static_cast<int>(index.size())).first->second, v});
    return r;
  };
  std::vector<Row> rows, diffs;
  std::vector<double> sign;
  for (const auto& e : examples) {
    rows.push_back(row(e.x));
    sign.push_back(e.success ? 1.0 : -1.0);
  }
  for (const auto& p : pairs) {
    std::map<int, double> d;
    for (const auto& [i, v] : row(p.better)) d[i] += v;
    for (const auto& [i, v] : row(p.worse)) d[i] -= v;
    diffs.emplace_back(d.begin(), d.end());
  }
  const int n = static_cast<int>(index.size());
  // The bias's vanishing prior keeps it defined when only pairs were given (they cancel it).
  std::vector<double> precision(n, options.l2);
  for (const auto& [name, i] : index)
    if (name == "bias") precision[i] = 1e-6;
    else if (name.rfind("category:", 0) == 0) precision[i] = options.category_l2;
  std::vector<double> w(n, 0.0);
  ceres::GradientProblem problem(new Objective(rows, sign, diffs, options.pair_weight, std::move(precision)));
  ceres::GradientProblemSolver::Options so;
  so.max_num_iterations = options.max_iterations;
  so.logging_type = ceres::SILENT;
  ceres::GradientProblemSolver::Summary summary;
  ceres::Solve(so, problem, w.data(), &summary);
  for (const auto& [name, i] : index) m.weights_[name] = w[i];
  m.examples_ = static_cast<int>(examples.size());
  m.pairs_ = static_cast<int>(pairs.size());
  double loss = 0;
  for (const auto& e : examples) {
    const double p = std::clamp(m.P(e.x), 1e-12, 1.0 - 1e-12);
    loss -= e.success ? std::log(p) : std::log(1.0 - p);
  }
  m.mean_log_loss_ = examples.empty() ? 0.0 : loss / examples.size();
  if (report) {
    report->converged = summary.termination_type == ceres::CONVERGENCE;
    report->iterations = static_cast<int>(summary.iterations.size());
    report->mean_log_loss = m.mean_log_loss_;
  }
  return m;
}

void StepSuccessModel::ToProto(records::StepSuccessModel* out) const {
  out->Clear();
  out->set_format_version(1);
  for (const auto& [name, w] : weights_) {
    auto* fw = out->add_weights();
    fw->set_feature(name);
    fw->set_weight(w);
  }
  out->set_examples(examples_);
  out->set_pairs(pairs_);
  out->set_mean_log_loss(mean_log_loss_);
}

bool StepSuccessModel::FromProto(const records::StepSuccessModel& in, std::string* error) {
  if (in.format_version() != 1) {
    *error = "step_success: format_version " + std::to_string(in.format_version()) + " (this build reads 1)";
    return false;
  }
  std::map<std::string, double> w;
  for (int i = 0; i < in.weights_size(); ++i) {
    const auto& fw = in.weights(i);
    if (fw.feature().empty() || !std::isfinite(fw.weight()) || !w.emplace(fw.feature(), fw.weight()).second) {
      *error = "step_success.weights[" + std::to_string(i) + "] (" + fw.feature() + "): empty, duplicated or not finite";
      return false;
    }
  }
  weights_ = std::move(w);
  examples_ = static_cast<int>(in.examples());
  pairs_ = static_cast<int>(in.pairs());
  mean_log_loss_ = in.mean_log_loss();
  return true;
}

}  // namespace mnemo::planning
