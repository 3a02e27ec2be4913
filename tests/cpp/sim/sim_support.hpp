#pragma once
// Helpers of the sim tests: scene paths (CMake-defined) and small geometric checks.
#include <d2f/sim/world.hpp>

#include <Eigen/Geometry>
#include <string>

namespace d2f::test {

inline std::string scene_file(const std::string& name) { return std::string(D2F_SCENES_DIR) + "/" + name + ".yaml"; }

inline sim::SceneOptions scene_options() {
  sim::SceneOptions o;
  o.robots_dir = D2F_ROBOTS_DIR;
  return o;
}

inline sim::World load_world(const std::string& name, std::uint64_t seed = 0) {
  return sim::World::from_scene_file(scene_file(name), seed, scene_options());
}

inline double yaw_of(const sim::Pose& T) { return std::atan2(T(1, 0), T(0, 0)); }

inline double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

}  // namespace d2f::test
