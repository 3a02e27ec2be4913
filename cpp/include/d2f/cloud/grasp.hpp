#pragma once
/// @file
/// Parallel-jaw grasp candidates on an object's point cloud (paper appendix "Grasp Selection": up to
/// 40 grasps, 20 proposed from the camera's view and 20 from a virtual camera looking straight down,
/// filtered for collisions). The paper uses AnyGrasp; here the candidates are antipodal contact
/// pairs found on the cloud's cross-section between the fingers (the outline there must lie within
/// the friction cone of the closing axis), with an approach direction chosen per view, checked
/// against a model of the Franka hand and the object's volume.
///
/// Grasp frame = TCP frame of the Franka (`panda_grasptarget`): z is the approach direction (out of
/// the palm), y the closing axis of the fingers, x = y × z; the origin lies between the fingertips.

#include <d2f/cloud/points.hpp>
#include <d2f/kin/robot_model.hpp>

#include <cstdint>
#include <vector>

namespace d2f::cloud {

/// The view a candidate was proposed from.
enum class GraspView { kCamera, kTopDown };

/// One candidate.
struct GraspCandidate {
  kin::Pose pose;      ///< TCP pose in the robot frame
  double width = 0.0;  ///< opening needed [m] (contact distance plus clearance)
  double score = 0.0;  ///< in [0, 1]: antipodal quality, cos(outline angle) at both contacts
  GraspView view = GraspView::kCamera;
  int contact_a = -1, contact_b = -1;  ///< indices of the two contact points
};

/// The Franka hand as boxes in the TCP frame, and the search settings.
struct GraspOptions {
  int per_view = 20;                  ///< candidates kept per view (paper: 20 + 20)
  int seeds = 150;                    ///< seed points tried per view
  double max_width = 0.08;            ///< Franka hand opening [m]
  double clearance = 0.008;           ///< added to each side of the contact distance [m]
  double friction_cone = 20.0 * M_PI / 180.0;  ///< max angle between the closing axis and a contact's surface normal
  double finger_length = 0.054;       ///< [m] from the TCP back towards the palm
  double finger_thickness = 0.015;    ///< [m] along the closing axis (Franka fingertip)
  double finger_breadth = 0.02;       ///< [m] along x
  double palm_depth = 0.06;           ///< [m] palm box behind the fingers' roots
  /// [m] how far the palm box reaches past the fingers' roots towards their tips. The Franka URDF's
  /// hand collision box ends 7.6 mm past the roots (at TCP − 39 mm): 0.0076 models the hand as the
  /// simulator has it. The default 0 keeps the earlier model: with the TCP at its fixed 15 mm depth,
  /// 0.0076 rejects drawer-handle grasps that work (Open Drawer seeds 1000–1009 non-oracle: 9/10 →
  /// 8/10; Open Oven unchanged, then at 1/10, measured before the flow-trust rule of
  /// `d2f.pipeline.plan.rigid_inliers`), and no shallower depth is tried yet.
  double palm_reach = 0.0;
  double palm_width = 0.20;           ///< [m] along y
  double palm_breadth = 0.065;        ///< [m] along x
  double table_height = -1e9;         ///< [m] nothing of the hand may go below this z (+ table_clearance)
  double table_clearance = 0.005;     ///< [m]
  int collision_tolerance = 2;        ///< object points allowed inside the hand (noise)
  /// Take the object as solid between the table and its observed surface (right for objects resting
  /// on the table, seen from one view); off for overhanging parts such as handles, whose underside
  /// is free space — then only the observed points and `obstacles` block the hand.
  bool solid_below_surface = true;
  double min_separation = 0.01;       ///< [m] between kept candidates of one view (or 30° apart)
  std::uint64_t seed = 0;
};

/// Proposes candidates on `points` with outward `normals` (N×3, unit): antipodal pairs within the
/// opening, approach chosen perpendicular to the closing axis and as close as possible to the view
/// direction (from `camera_position` towards the grasp, or straight down), then filtered for
/// collisions of the hand with the object cloud, with `obstacles` (M×3, may be empty) and with the
/// table plane; best first, at most `per_view` per view.
/// @throws std::invalid_argument on mismatched or non-finite inputs, points, obstacles or camera
///   beyond kMaxCoordinate, or bad options (every hand size finite and > 0, margins finite and ≥ 0,
///   friction_cone in (0, π/2), table_height finite).
std::vector<GraspCandidate> grasp_candidates(const Eigen::Ref<const Points>& points, const Eigen::Ref<const Points>& normals,
                                             const Eigen::Vector3d& camera_position,
                                             const Eigen::Ref<const Points>& obstacles, const GraspOptions& options);

}  // namespace d2f::cloud
