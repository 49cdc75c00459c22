#include "centroid_refiner.h"

#include <algorithm>

#include <ceres/ceres.h>

namespace mnemo::memory {
namespace {

struct PointResidual {
  PointResidual(const Eigen::Vector3d& p, double sigma) : p_(p), inv_sigma_(1.0 / sigma) {}
  template <class T>
  bool operator()(const T* c, T* r) const {
    for (int k = 0; k < 3; ++k) r[k] = (c[k] - T(p_[k])) * T(inv_sigma_);
    return true;
  }
  Eigen::Vector3d p_;
  double inv_sigma_;
};

struct HeightPrior {
  HeightPrior(double z, double sigma) : z_(z), inv_sigma_(1.0 / sigma) {}
  template <class T>
  bool operator()(const T* c, T* r) const {
    r[0] = (c[2] - T(z_)) * T(inv_sigma_);
    return true;
  }
  double z_, inv_sigma_;
};

}  // namespace

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

Eigen::Vector3d MedianCentroid(const std::vector<PointObservation>& obs) {
  std::vector<double> c[3];
  for (const auto& o : obs) {
    for (int k = 0; k < 3; ++k) c[k].push_back(o.point[k]);
  }
  return obs.empty() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(Median(c[0]), Median(c[1]), Median(c[2]));
}

Eigen::Vector3d MeanCentroid(const std::vector<PointObservation>& obs) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (const auto& o : obs) s += o.point;
  return obs.empty() ? s : Eigen::Vector3d(s / obs.size());
}

RefineSummary RefineCentroid(const std::vector<PointObservation>& obs, const RefineOptions& options) {
  RefineSummary out;
  if (obs.empty()) {
    out.message = "no observations";
    return out;
  }
  const Eigen::Vector3d start = options.start_from_median ? MedianCentroid(obs) : MeanCentroid(obs);
  double c[3] = {start.x(), start.y(), start.z()};
  ceres::Problem::Options po;
  // Loss functions are created per problem and owned by it.
  po.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  for (const auto& o : obs) {
    ceres::LossFunction* loss = nullptr;
    // Ceres' `a` is the scale of the residual norm (here in sigma units), not its square.
    if (options.loss == RefineOptions::Loss::kHuber) loss = new ceres::HuberLoss(options.loss_scale);
    if (options.loss == RefineOptions::Loss::kCauchy) loss = new ceres::CauchyLoss(options.loss_scale);
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PointResidual, 3, 3>(new PointResidual(o.point, o.sigma)), loss, c);
  }
  if (options.support_prior) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<HeightPrior, 1, 3>(new HeightPrior(options.support_z, options.support_sigma)),
                             nullptr, c);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = options.max_iterations;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  out.centroid = Eigen::Vector3d(c[0], c[1], c[2]);
  out.usable = out.centroid.allFinite() && summary.termination_type != ceres::FAILURE;
  out.iterations = static_cast<int>(summary.iterations.size());
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.message = summary.message;
  return out;
}

}  // namespace mnemo::memory
