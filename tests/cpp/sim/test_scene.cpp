// Scene files: the shipped scenes load; each class of bad input names its field; sampling is seeded.
#include <d2f/sim/scene.hpp>
#include <d2f/sim/world.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "sim/sim_support.hpp"

namespace d2f::sim {
namespace {

constexpr const char* kMinimal = R"(
name: minimal
bodies:
  - name: table
    static: true
    shapes: [{type: box, size: [1, 1, 0.05], pose: {xyz: [0, 0, -0.025]}}]
  - name: box
    mass: 0.1
    shapes: [{type: box, size: [0.05, 0.05, 0.05], pose: {xyz: [0, 0, 0.025]}}]
)";

// Expects parse_scene(text) to throw std::invalid_argument whose message contains every fragment.
void expect_error(const std::string& yaml, std::initializer_list<const char*> fragments) {
  try {
    parse_scene(yaml, ".", test::scene_options());
    FAIL() << "no error for:\n" << yaml;
  } catch (const std::invalid_argument& e) {
    for (const char* f : fragments) EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what() << "\nlacks: " << f;
  }
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return s.replace(pos, from.size(), to);
}

TEST(SimScene, ShippedScenesLoadAndBuild) {
  for (const char* name : {"push_t", "bread_in_bowl", "open_oven", "open_drawer", "open_door"}) {
    const Scene s = load_scene_file(test::scene_file(name), test::scene_options());
    EXPECT_EQ(s.name, name);
    EXPECT_NE(s.task.type, TaskType::kNone) << name;
    EXPECT_FALSE(s.cameras.empty()) << name;
    World w = World::from_scene(s, 3);
    w.step(10);
    EXPECT_FALSE(w.success().success) << name << ": " << w.success().message;
  }
}

TEST(SimScene, MissingFieldIsNamed) {
  expect_error(replace(kMinimal, "    mass: 0.1\n", ""), {"bodies[1].mass", "missing required field"});
  expect_error(replace(kMinimal, "name: minimal\n", ""), {"'name'", "missing"});
  expect_error(replace(kMinimal, ", size: [0.05, 0.05, 0.05]", ""), {"bodies[1].shapes[0].size", "missing"});
}

TEST(SimScene, NegativeMassIsNamed) {
  expect_error(replace(kMinimal, "mass: 0.1", "mass: -0.1"), {"bodies[1].mass", "-0.1"});
}

TEST(SimScene, UnknownShapeIsNamed) {
  expect_error(replace(kMinimal, "{type: box, size: [0.05", "{type: cone, size: [0.05"), {"bodies[1].shapes[0].type", "cone", "expected box"});
}

TEST(SimScene, MissingMeshFileIsNamed) {
  expect_error(replace(kMinimal, "{type: box, size: [0.05, 0.05, 0.05], pose: {xyz: [0, 0, 0.025]}}", "{type: mesh, file: no_such.obj}"),
               {"bodies[1].shapes[0].file", "no_such.obj", "does not exist"});
}

TEST(SimScene, UnreadableMeshIsNamed) {
  const std::string dir = ::testing::TempDir();
  std::ofstream(dir + "/empty.obj") << "# no faces\nv 0 0 0\n";
  std::string yaml = replace(kMinimal, "{type: box, size: [0.05, 0.05, 0.05], pose: {xyz: [0, 0, 0.025]}}", "{type: mesh, file: empty.obj}");
  try {
    parse_scene(yaml, dir);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bodies[1].shapes[0].file"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no faces"), std::string::npos) << e.what();
  }
}

TEST(SimScene, OtherMistakesAreNamed) {
  expect_error(replace(kMinimal, "    mass: 0.1\n", "    mass: 0.1\n    colour: red\n"), {"bodies[1].colour", "unknown field"});
  expect_error(replace(kMinimal, "size: [1, 1, 0.05]", "size: [1, 1]"), {"bodies[0].shapes[0].size", "3 numbers"});
  expect_error(replace(kMinimal, "name: box", "name: table"), {"bodies[1].name", "duplicate"});
  expect_error(std::string(kMinimal) + "task: {type: push_t, object: nothing, goal: {}}\n", {"task.object", "nothing"});
  expect_error(std::string(kMinimal) + "cameras: [{width: 10, height: 10, fov_y: 0.8}]\n", {"cameras[0].T_robot_cam"});
  expect_error("name: [unclosed", {"not valid YAML"});
  expect_error(std::string(kMinimal) + "pusher: {body: robot}\n", {"pusher.body", "robot:"});
  expect_error(std::string(kMinimal) + "pusher: {body: hand}\n", {"pusher.body", "hand"});
  EXPECT_THROW(load_scene_file("/no/such/scene.yaml"), std::invalid_argument);
}

TEST(SimScene, SamplingIsSeededAndWithinRanges) {
  const Scene s = load_scene_file(test::scene_file("push_t"), test::scene_options());
  const Pose nominal = s.bodies[2].pose;
  bool differs = false;
  for (std::uint64_t seed = 0; seed < 50; ++seed) {
    const Scene a = sample_scene(s, seed), b = sample_scene(s, seed);
    EXPECT_EQ(a.bodies[2].pose, b.bodies[2].pose);
    const Eigen::Vector3d d = a.bodies[2].pose.block<3, 1>(0, 3) - nominal.block<3, 1>(0, 3);
    EXPECT_LE(std::abs(d.x()), 0.08 + 1e-12);
    EXPECT_LE(std::abs(d.y()), 0.08 + 1e-12);
    EXPECT_EQ(d.z(), 0.0);
    differs = differs || !a.bodies[2].pose.isApprox(sample_scene(s, seed + 1).bodies[2].pose);
  }
  EXPECT_TRUE(differs);
  // The oven lies on its arc, facing the robot base.
  const Scene oven = load_scene_file(test::scene_file("open_oven"), test::scene_options());
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const Pose T = sample_scene(oven, seed).articulations[0].pose;
    const double r = T.block<2, 1>(0, 3).norm();
    EXPECT_GE(r, 0.6 - 1e-12);
    EXPECT_LE(r, 0.7 + 1e-12);
    const Eigen::Vector2d front = -T.block<2, 1>(0, 0);  // authored facing −x
    EXPECT_GT(front.dot(-T.block<2, 1>(0, 3).normalized()), std::cos(0.1) - 1e-9);
  }
}

TEST(SimScene, ObjMeshBodyFallsAndRests) {
  const std::string dir = ::testing::TempDir();
  {
    std::ofstream obj(dir + "/cube.obj");
    obj << "o cube\n";
    for (int i = 0; i < 8; ++i) obj << "v " << ((i & 1) ? 0.02 : -0.02) << " " << ((i & 2) ? 0.02 : -0.02) << " " << ((i & 4) ? 0.02 : -0.02) << "\n";
    obj << "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
  }
  const std::string yaml = std::string(kMinimal).substr(0, std::string(kMinimal).find("  - name: box")) +
                           "  - name: box\n    mass: 0.1\n    shapes: [{type: mesh, file: cube.obj}]\n    pose: {xyz: [0, 0, 0.1]}\n";
  World w = World::from_scene(parse_scene(yaml, dir), 0);
  w.step(480);
  EXPECT_NEAR(w.body_pose("box")(2, 3), 0.02, 2e-3);
}

}  // namespace
}  // namespace d2f::sim
