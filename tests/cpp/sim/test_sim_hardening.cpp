// Issue 14 reproducers for the simulator: a scene shape of 1e308 loaded and the joints went NaN after
// stepping; a singular camera K rendered; restore_state accepted random values of the right length
// when the layout was not fingerprinted (and cast an unchecked step count to int).
#include <d2f/sim/scene.hpp>
#include <d2f/sim/world.hpp>

#include <gtest/gtest.h>

#include "expect_refused.hpp"

#include <cmath>
#include <random>
#include <string>

#include "sim/sim_support.hpp"

namespace d2f::sim {
namespace {

std::string scene_with(const std::string& box_size, const std::string& mass = "0.1") {
  return "name: s\nbodies:\n  - name: table\n    static: true\n    shapes: [{type: box, size: [1, 1, 0.05]}]\n"
         "  - name: box\n    mass: " + mass + "\n    shapes: [{type: box, size: " + box_size + ", pose: {xyz: [0, 0, 0.1]}}]\n";
}

TEST(SimHardening, HugeShapesAndMassesAreRefusedAtLoad) {
  EXPECT_REFUSED(parse_scene(scene_with("[1e308, 0.05, 0.05]")), "box size 1e+308 m must lie in (0, 100] m");
  EXPECT_REFUSED(parse_scene(scene_with("[0.05, 0.05, 0.05]", "1e308")), "mass 1e+308 kg");
  EXPECT_REFUSED(parse_scene(scene_with("[0.05, 0.05, 0.05]", "1e-300")), "mass 1e-300 kg");
  // A scene built in code goes through the same check when the world is built.
  Scene s = parse_scene(scene_with("[0.05, 0.05, 0.05]"));
  World ok = World::from_scene(s, 0);
  ok.step(10);
  s.bodies[1].shapes[0].size.x() = 1e308;
  EXPECT_REFUSED(World::from_scene(s, 0), "body 'box' shape 0: box size 1e+308 m");
  s = parse_scene(scene_with("[0.05, 0.05, 0.05]"));
  s.bodies[1].pose(0, 3) = 1e300;
  EXPECT_REFUSED(World::from_scene(s, 0), "translation");
  s = parse_scene(scene_with("[0.05, 0.05, 0.05]"));
  s.bodies[1].material.friction = 1e308;
  EXPECT_REFUSED(World::from_scene(s, 0), "friction 1e+308");
  s = parse_scene(scene_with("[0.05, 0.05, 0.05]"));
  s.physics.gravity.z() = -1e308;
  EXPECT_REFUSED(World::from_scene(s, 0), "gravity");
  // Joint dynamics of a shipped articulated scene.
  Scene door = load_scene_file(test::scene_file("open_door"), test::scene_options());
  ASSERT_FALSE(door.articulations.empty());
  ASSERT_FALSE(door.articulations[0].links.empty());
  door.articulations[0].links[0].joint.damping = 1e308;
  EXPECT_REFUSED(World::from_scene(door, 0), "damping 1e+308");
  door = load_scene_file(test::scene_file("open_door"), test::scene_options());
  door.articulations[0].links[0].joint.spring_stiffness = -1.0;
  EXPECT_REFUSED(World::from_scene(door, 0), "spring_stiffness");
}

TEST(SimHardening, ASingularOrNonPinholeCameraIsRefused) {
  World w = World::from_scene(parse_scene(scene_with("[0.05, 0.05, 0.05]")), 0);
  Camera c;
  c.width = 32;
  c.height = 24;
  c.K << 30, 0, 16, 0, 30, 12, 0, 0, 1;
  c.T_robot_cam = look_at(Eigen::Vector3d(0.5, 0, 0.5), Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ());
  EXPECT_EQ(w.render(c).width, 32);
  for (int r = 1; r < 3; ++r) {
    for (int col = 0; col < r; ++col) {
      Camera bad = c;
      bad.K(r, col) = 5.0;  // below the diagonal: not a pinhole K
      EXPECT_REFUSED(w.render(bad), "camera K must be");
    }
  }
  Camera singular = c;
  singular.K(2, 2) = 0.0;
  EXPECT_REFUSED(w.render(singular), "camera K must be");
  Camera huge = c;
  huge.K(0, 0) = 1e300;  // beyond float: the rasteriser would see inf
  EXPECT_REFUSED(w.render(huge), "camera K must be");
  Camera far = c;
  far.far = 1e300;
  EXPECT_REFUSED(w.render(far), "near < far");
}

// Vertices just past the near plane project far beyond int's range (fx up to 1e7 is accepted): the
// rasteriser clips its pixel boxes in float before any cast (before, a cast out of int's range: UB).
TEST(SimHardening, ExtremeProjectionsRenderWithoutOverflow) {
  World w = World::from_scene(parse_scene(scene_with("[0.05, 0.05, 0.05]")), 0);
  Camera c;
  c.width = 16;
  c.height = 16;
  c.K << 1e7, 0, 8, 0, 1e7, 8, 0, 0, 1;
  c.near = 0.001;
  c.T_robot_cam = look_at(Eigen::Vector3d(0.03, 0.2, 0.1), Eigen::Vector3d(0.0, 0.0, 0.1), Eigen::Vector3d::UnitZ());
  const RgbdImage img = w.render(c);
  for (const float d : img.depth) EXPECT_TRUE(std::isfinite(d) && d >= 0.0f);
  Scene s = parse_scene(scene_with("[0.05, 0.05, 0.05]"));
  s.bodies[1].material.texture_scale = 1e-300;  // q = p / scale would be inf in float
  EXPECT_REFUSED(World::from_scene(s, 0), "texture_scale");
}

TEST(SimHardening, RestoreStateRefusesValuesTheWorldCannotHold) {
  World w = test::load_world("push_t", 0);
  w.step(5);
  const WorldState saved = w.save_state();
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> u(-1e3, 1e3);
  for (int trial = 0; trial < 20; ++trial) {
    WorldState random{0.1, std::vector<double>(saved.values.size()), 0};  // layout 0: not fingerprinted
    for (double& v : random.values) v = u(rng);
    EXPECT_REFUSED(w.restore_state(random), "restore_state: value ");
  }
  WorldState steps = saved;
  steps.layout = 0;
  steps.values[0] = 1e300;  // was cast to int: undefined behaviour
  EXPECT_REFUSED(w.restore_state(steps), "the step count");
  steps.values[0] = 2.5;
  EXPECT_REFUSED(w.restore_state(steps), "the step count");
  WorldState rotation = saved;
  rotation.layout = 0;
  rotation.values[4] = 2.0;  // the first body's basis
  EXPECT_REFUSED(w.restore_state(rotation), "not a rotation");
  WorldState time = saved;
  time.time = -1.0;
  EXPECT_REFUSED(w.restore_state(time), "time");
  // What it saved, it restores, fingerprinted or not.
  w.restore_state(saved);
  WorldState unfingerprinted = saved;
  unfingerprinted.layout = 0;
  w.restore_state(unfingerprinted);
  w.step(5);
  for (const auto& name : w.body_names()) EXPECT_TRUE(w.body_pose(name).allFinite()) << name;
}

}  // namespace
}  // namespace d2f::sim
