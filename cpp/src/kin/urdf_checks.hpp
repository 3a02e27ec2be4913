#pragma once
// Checks of URDF input that urdfdom and kdl_parser do not make, shared by the kinematic model and
// the simulator's robot loader (both parse raw URDF text). Each throws std::invalid_argument with a
// one-line message naming the problem and `origin` (e.g. "file 'x.urdf'").
#include <urdf_model/model.h>

#include <string>

namespace d2f::kin::detail {

/// Deepest element nesting accepted in URDF text (a URDF needs about 6; tinyxml2 recurses per level
/// and overflows the stack on a few ten thousand).
constexpr int kMaxUrdfDepth = 100;

/// Largest |joint origin offset| [m] and |axis component| accepted: finite but huge values (1e308)
/// sum to inf along a chain.
constexpr double kMaxUrdfLength = 1e3;
/// Largest |position limit| [rad or m] accepted: IK draws restarts uniformly between the limits.
constexpr double kMaxUrdfLimit = 1e6;

/// Refuses text nested deeper than kMaxUrdfDepth elements, before any XML parser recurses into it.
void check_urdf_text(const std::string& xml, const std::string& origin);

/// Refuses what would make a tree walk hang or a chain compute NaN: a joint whose parent is its own
/// child, a link that is the child of two joints, a cycle of joints, a moving joint whose axis is
/// zero, not finite or beyond kMaxUrdfLength, joint origins beyond kMaxUrdfLength, position limits
/// beyond kMaxUrdfLimit, and velocity or effort limits that are not > 0.
/// URDF requires both attributes of <limit> and urdfdom refuses a <limit> without them, so 0 is an
/// explicit zero, not "not given": it was read as "unlimited" before and is refused now. (A
/// continuous joint without <limit> stays unlimited.)
/// On failure it first clears every link's child lists: urdfdom links own their children through
/// shared_ptr, so a cycle in a refused model would otherwise never be freed.
void check_urdf_model(urdf::ModelInterface& model, const std::string& origin);

}  // namespace d2f::kin::detail
