#pragma once
// Robust centroid estimation with Ceres: each entity keeps its recent observed segment centroids
// p_i with a depth-dependent uncertainty sigma_i; the centroid c minimises
//   sum_i rho(|c - p_i|^2 / sigma_i^2)  [+ ((c_z - z_support) / sigma_support)^2]
// with a Huber or Cauchy loss rho. The points are a view's back-projected mask points (mask bleed
// onto the background and the support surface makes outliers of some), each with the depth and
// pose uncertainty of the object's range in its view, larger towards the mask's boundary. The solve starts from the plain mean, not from a robust estimate: the loss
// does the work. The optional support prior says an object resting on a surface has its centre a
// little above the top.
#include <string>
#include <vector>

#include <Eigen/Core>

namespace mnemo::memory {

struct PointObservation {
  Eigen::Vector3d point;  ///< world, metres
  double sigma = 0.02;    ///< metres, isotropic
};

struct RefineOptions {
  enum class Loss { kHuber, kCauchy, kNone };
  Loss loss = Loss::kCauchy;
  double loss_scale = 2.0;      ///< in sigma units: residuals beyond this are down-weighted
  bool support_prior = false;
  double support_z = 0;         ///< expected centre height, metres (top + half height)
  double support_sigma = 0.05;  ///< metres
  int max_iterations = 25;
  bool start_from_median = false;  ///< start at the coordinate-wise median instead of the mean
};

struct RefineSummary {
  bool usable = false;  ///< a finite centroid came out
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  int iterations = 0;
  double initial_cost = 0, final_cost = 0;
  std::string message;  ///< Ceres' termination message
};

RefineSummary RefineCentroid(const std::vector<PointObservation>& observations, const RefineOptions& options);

/// The baseline: the plain mean of the observations.
Eigen::Vector3d MeanCentroid(const std::vector<PointObservation>& observations);
/// The other baseline: the coordinate-wise median (upper median for an even count).
Eigen::Vector3d MedianCentroid(const std::vector<PointObservation>& observations);
/// Upper median of a non-empty sample (shared by the proposer's per-view segment centres).
double Median(std::vector<double> v);

}  // namespace mnemo::memory
