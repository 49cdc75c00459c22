#pragma once
// The built-in op proposer: detections -> 3D segments -> one-to-one association with existing
// entities (category and 3D gating, Hungarian) -> Add for new objects (after a second sighting,
// so a one-frame phantom never enters memory), Update for moved, re-labelled (a closer view wins)
// or re-related ones, Remove for entities that should be visible here, are not occluded per the
// depth image, yet are absent for several frames. Centroids are refined with Ceres. Held objects
// follow the gripper; relations come from geometry (which furniture supports or contains it).
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "centroid_refiner.h"
#include "memory.h"
#include "planning/label_model.h"

namespace mnemo::memory {

struct DetectionView {
  std::string label;
  float score = 1;
  int u_min = 0, v_min = 0, u_max = 0, v_max = 0;
  uint16_t mask_value = 0;
};

struct ProposerOptions {
  int pixel_step = 2;                ///< sample every n-th mask pixel in u and v
  int min_points = 6;                ///< fewer valid 3D points: the detection is ignored
  double association_gate_m = 0.5;  ///< association gate for the same category
  double relabel_gate_m = 0.25;      ///< ... for another category (a confusion, maybe corrected)
  /// A segment farther than this from its entity's centroid, and farther than
  /// moved_extent_share x the largest extent the entity was seen with, is the object moved: its
  /// track starts again from that view. With a real detector 0.5 is right (a view of part of a
  /// large object, a chair's back-rest, is no move); 0 keeps moved_m alone, which the simulated
  /// detector needs: it merges touching objects into one detection, whose extent would then hold
  /// a small object in place when it was moved.
  double moved_m = 0.3;
  double moved_extent_share = 0;
  /// Detectors split a partly occluded object into pieces: detections of one label in one
  /// frame whose boxes touch (at most `fragment_gap_px` apart) and whose 3D centres are within
  /// `fragment_gate_m` are one object's fragments, fused into one segment before association
  /// (unfused, one-to-one association makes the second piece a duplicate entity). A negative
  /// gap disables it.
  int fragment_gap_px = 3;
  double fragment_gate_m = 0.5;
  /// Frames a new object must be seen in before Add. 1 measured best even with the faulty
  /// detector: a phantom that gets in is removed by negative evidence a few frames later.
  int min_sightings = 1;
  int candidate_ttl_frames = 30;
  double candidate_gate_m = 0.4;
  /// One object can become two entities of its label (a view whose centre bleed or a cut
  /// moved beyond the gates, a fragment the fusion missed); one-to-one association then feeds
  /// one and leaves the other standing, often where the first one's surface hides it from
  /// negative evidence. Entities of one label within `merge_gate_m` of each other are merged
  /// (the one with more evidence takes the other's views and votes) unless they have had
  /// segments of their own in one frame `merge_codetected_frames` times (once may be a split
  /// detection; twice is two objects) or in the current frame. 0 disables.
  double merge_gate_m = 0.5;
  int merge_codetected_frames = 2;
  /// With a label model: two categories of which one's entities turned out to be the other at
  /// least this often are ones the detector confuses. Their entities merge as one category's do
  /// (merge_gate_m, the codetection rule), under the category their votes together say: one
  /// object labelled one way from some viewpoints and the other way from others becomes two
  /// entities, each fed by its own label's views and each holding up the other's negative evidence.
  double confused_share = 0.1;
  int remove_after_misses = 4;       ///< frames expected-visible-but-absent before Remove
  double negative_max_range_m = 2.5; ///< beyond this a miss is no evidence (detectors miss far things)
  double min_expected_px = 20;       ///< expected smaller than this in the image: no evidence
  double occlusion_margin_m = 0.15;
  int max_observations = 30;
  /// A view's vote for its label weighs score^power / distance: a detector's confused or
  /// doubtful views score lower, and a closer view is more trustworthy. 0: 1 / distance alone.
  /// 2 measured best of 0, 1 and 2 on bench memory (faulty detector).
  double label_score_power = 2;
  /// With a learned label model (GeometricProposer::SetLabelModel): a label whose entities were
  /// gone at least this often when the robot came to check needs one more sighting before Add.
  double gone_gate = 0.5;
  /// A segment whose interior (weighted as by mask_interior_power) has valid depth on less than this
  /// share is ignored: an object beyond the sensor's range, its mask's depth all bleed. 0: off.
  double min_valid_depth_share = 0.5;
  /// Views cut by the image border place an entity only until a whole view of it arrives.
  bool whole_views_place = true;
  double sigma_a_m = 0.01, sigma_b_per_m = 0.01;  ///< depth sigma of a point = a + b z^2
  /// Localisation uncertainty of a point seen at range z: pose_sigma_m + pose_sigma_rad * z.
  double pose_sigma_m = 0.05, pose_sigma_rad = 0.035;
  /// Back-projected mask points kept per view for the centroid refinement.
  int points_per_view = 16;
  /// Trust in a mask pixel grows with its distance to the mask's boundary: its weight is
  /// (distance / the mask's deepest distance)^mask_interior_power, in the view's medians and in the
  /// refinement (sigma / sqrt(weight)). 0: every pixel alike.
  double mask_interior_power = 4;
  bool refine_centroids = true;      ///< Ceres; false: the running mean
  /// Objects resting on a surface: a prior that the centre is `support_offset_m` above its top.
  /// A camera sees an object's front: push the segment centre this share of its apparent width
  /// further along the viewing ray, towards the object's middle (0 disables).
  double depth_offset_share = 0.5;
  bool support_prior = false;  // measured: worse on the sim (the centre height varies with the object)
  double support_offset_m = 0.05;
  double support_sigma_m = 0.05;
  RefineOptions refine_options;
};

struct FrameReport {
  std::vector<Op> ops;   ///< what was applied (Add ops carry their new ids)
  int segments = 0;
  int matched = 0;
  /// (detection index, entity id) for every detection that updated or added an entity: which
  /// entity each detection went into (evaluation matches entities to objects by it).
  std::vector<std::pair<int, uint32_t>> detection_entity;
};

class GeometricProposer {
 public:
  explicit GeometricProposer(const ProposerOptions& options = {}) : options_(options) {}

  /// What the robot's checks taught it about its labels (the policy's perception model; shared,
  /// read-only; nullptr: none, every label taken at its word). With one, an entity's category is
  /// the posterior over what its views' labels turn out to be, its confidence that share times
  /// the chance that something is there, and a label often gone needs one more sighting.
  void SetLabelModel(std::shared_ptr<const planning::LabelModel> model) { labels_ = std::move(model); }

  /// Proposes and applies this frame's ops to `memory`. `mask` is the detector's label image
  /// (width*height, value = Detection::mask_value). False with `error` only if the memory
  /// rejected the batch (a bug: the proposer's ops are valid by construction).
  bool ProcessFrame(Memory* memory, const FrameView& frame, const std::vector<DetectionView>& detections,
                    const uint16_t* mask, FrameReport* report, std::string* error);

  /// What a successful skill implies (pick -> held, place -> on/in, open/close); returns the
  /// entity changes as Update ops without pixels (u = v = -1).
  std::vector<Op> ApplyAction(Memory* memory, const std::string& skill, const std::vector<std::string>& args);

  /// A pick of entity `name` failed and the robot's close look at the spot saw a `category`
  /// there instead (ActionResult::seen_instead): the entity was a confusion. It is relabelled
  /// (and renamed, category_id), and the look outweighs the votes of earlier views, which made
  /// the confusion. Returns the Update op, or nothing if `name` is not a movable entity.
  std::vector<Op> ApplyFailedPick(Memory* memory, const std::string& name, const std::string& category);

  /// Held objects follow the gripper: called with the robot base pose.
  void OnRobotPose(Memory* memory, const Eigen::Isometry3d& world_T_base);

  /// Forget all tracks (new episode).
  void Reset() {
    tracks_.clear();
    candidates_.clear();
    acting_on_.clear();
  }

  /// An action that will pick entity `name` is under way: its frames may show the spot empty
  /// (the object rises into the hand, which the camera does not see) before its result says so,
  /// and that is no evidence that the object is gone. Until ActionDone, the entity collects no
  /// misses. Unknown names are ignored.
  void ActingOn(const Memory& memory, const std::string& name);
  /// The action's result arrived (ApplyAction / ApplyFailedPick follow).
  void ActionDone() { acting_on_.clear(); }

  /// The running-mean centroid kept beside the refined one (for the benchmark's comparison).
  bool MeanCentroidOf(uint32_t id, Eigen::Vector3d* out) const;
  /// Baseline: the coordinate-wise median of the entity's kept points.
  bool MedianCentroidOf(uint32_t id, Eigen::Vector3d* out) const;

  /// The furniture an object at `p` rests on or in, by geometry; "" when none.
  static void InferRelation(const Memory& memory, const Eigen::Vector3d& p, std::string* relation, std::string* target);

 private:
  struct Segment {
    std::string label;
    float score = 1;         // the detector's confidence
    Eigen::Vector3d center;  // median of the points
    int u = 0, v = 0;        // pixel whose point is nearest the median
    double depth = 0;        // metres
    double extent_px = 0;
    double extent_m = 0;     // extent_px at the segment's depth, metres
    double sigma = 0.02;
    /// Back-projected mask points of this view (bleed included), each with its depth and
    /// pose uncertainty: what the refinement fits.
    std::vector<PointObservation> points;
    std::vector<int> detections;  // indices in the frame's detections (several: fused fragments)
    bool truncated = false;       // its box touches the image border: part of the object is out of view
  };
  struct Track {
    std::vector<PointObservation> observations;  // points of the last max_observations views
    std::vector<int> view_sizes;                 // points per kept view, oldest first
    int whole_views = 0;                         // views not cut by the image border
    std::map<std::string, double> votes;  // label -> sum of 1/distance
    std::map<std::string, double> scored;  // label -> sum of score/distance (<= votes)
    /// label -> sum of score^label_score_power / distance: what decides the entity's category.
    std::map<std::string, double> label_evidence;
    int misses = 0;
    double apparent_size = 0;  // extent_px * depth: expected pixels at distance z = this / z
    double largest_extent_m = 0;  // the largest extent any view showed, metres (extent_px * depth / fx)
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    int mean_n = 0;
    std::map<uint32_t, int> codetected;  // entity id -> frames both had segments of their own
  };
  struct Candidate {
    Segment segment;
    int sightings = 1;
    uint64_t last_frame = 0;
    std::vector<Segment> views;
  };

  /// `d`'s box and label with the pixels of every mask value in `values` (one detection, or
  /// the fragments of one object with `d`'s box their union).
  bool ExtractSegment(const FrameView& frame, const DetectionView& d, const std::vector<uint16_t>& values,
                      const uint16_t* mask, Segment* out) const;
  /// The frame's segments, fragments of one object fused.
  std::vector<Segment> Segments(const FrameView& frame, const std::vector<DetectionView>& detections,
                                const uint16_t* mask) const;
  void Observe(Track* t, const Segment& s);
  /// Drops a track's oldest views beyond max_observations (its points with them).
  void KeepLastViews(Track* t) const;
  Eigen::Vector3d Estimate(const Memory& memory, const Track& t) const;
  /// The track's category: its label evidence's winner, or with a label model the winner of what
  /// the evidence's labels turn out to be.
  std::string Category(const Track& t) const;
  /// Entity::confidence of a track's category.
  float Confidence(const Track& t) const;
  /// `label` outweighs every view of entity `id` so far (later views still add to it), as a look
  /// from within reach or the gripper's own knowledge does; the entity's confidence follows.
  void Outvote(Memory* memory, uint32_t id, const std::string& label);
  /// Merges entities of one label that are one object (ProposerOptions::merge_gate_m); `given`:
  /// the entities this frame's segments went to. Its ops are applied and appended to `report`.
  bool MergeTwins(Memory* memory, const FrameView& frame, const std::set<uint32_t>& given, FrameReport* report,
                  std::string* error);
  bool ExpectedVisible(const Memory& memory, const Entity& e, const Track& t, const FrameView& frame) const;
  /// An entity's track when it has one (reads never create one).
  const Track* FindTrack(uint32_t id) const;
  /// Drops a removed entity's track and its id from the others' codetected counts (entity ids are
  /// never reused, so a stale count would only grow the maps until the episode's Reset).
  void ForgetTrack(uint32_t id);

  ProposerOptions options_;
  std::shared_ptr<const planning::LabelModel> labels_;
  Eigen::Isometry3d last_base_ = Eigen::Isometry3d::Identity();  // world_T_base, from OnRobotPose
  bool have_base_ = false;
  std::map<uint32_t, Track> tracks_;
  std::set<uint32_t> acting_on_;  // entity ids an action under way picks (ActingOn)
  std::vector<Candidate> candidates_;
};

}  // namespace mnemo::memory
