// Physics sanity (issue 4 acceptance): rest, pushes, grasp-and-lift, articulated objects, stability,
// determinism and save/restore.
#include <d2f/kin/robot_model.hpp>
#include <d2f/sim/world.hpp>

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cstring>
#include <random>

#include "sim/sim_support.hpp"
#include "test_support.hpp"

namespace d2f::sim {
namespace {

using test::load_world;

Eigen::Vector3d position(const Pose& T) { return T.block<3, 1>(0, 3); }

TEST(SimPhysics, ObjectsAtRestStayAtRestForTenSeconds) {
  for (const char* name : {"push_t", "bread_in_bowl"}) {
    World w = load_world(name, 7);
    w.step(12);  // let contacts form
    std::vector<Pose> before;
    for (const auto& b : w.body_names()) before.push_back(w.body_pose(b));
    w.step(static_cast<int>(std::round(10.0 / w.timestep())));
    const auto names = w.body_names();
    for (std::size_t i = 0; i < names.size(); ++i) {
      const double drift = (position(w.body_pose(names[i])) - position(before[i])).norm();
      EXPECT_LT(drift, 1e-3) << name << "/" << names[i] << " drifted " << drift * 1e3 << " mm";
      const Eigen::Matrix3d R = before[i].block<3, 3>(0, 0).transpose() * w.body_pose(names[i]).block<3, 3>(0, 0);
      EXPECT_LT(Eigen::AngleAxisd(R).angle(), 1e-2) << name << "/" << names[i];
    }
  }
}

TEST(SimPhysics, EverySampledSceneStartsAtRest) {
  // Random placements must not start in contact overlap, and joints must not sag on their own.
  for (const char* name : {"push_t", "bread_in_bowl", "open_oven", "open_drawer", "open_door"}) {
    for (std::uint64_t seed = 0; seed < 8; ++seed) {
      World w = load_world(name, seed);
      std::vector<Pose> p0;
      for (const auto& b : w.body_names()) p0.push_back(w.body_pose(b));
      std::vector<Eigen::VectorXd> j0;
      for (const auto& a : w.articulation_names()) j0.push_back(w.joint_positions(a));
      const Eigen::VectorXd q0 = w.has_robot() ? w.robot_q() : Eigen::VectorXd();
      w.step(240);
      const auto bodies = w.body_names();
      for (std::size_t i = 0; i < bodies.size(); ++i)
        EXPECT_LT((position(w.body_pose(bodies[i])) - position(p0[i])).norm(), 1e-3) << name << " seed " << seed << " " << bodies[i];
      const auto arts = w.articulation_names();
      for (std::size_t i = 0; i < arts.size(); ++i)
        EXPECT_LT((w.joint_positions(arts[i]) - j0[i]).cwiseAbs().maxCoeff(), 1e-3) << name << " seed " << seed << " " << arts[i];
      if (w.has_robot()) EXPECT_LT((w.robot_q() - q0).cwiseAbs().maxCoeff(), 1e-3) << name << " seed " << seed;
    }
  }
}

TEST(SimPhysics, PushMovesTheTBlockAlongThePushByAboutTheDistance) {
  for (const double yaw : {0.0, 0.7, -2.0}) {
    World w = load_world("push_t", 0);
    Pose T = Pose::Identity();
    T.block<3, 3>(0, 0) = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.block<3, 1>(0, 3) = Eigen::Vector3d(0.55, 0.0, 0.02);
    w.set_body_pose("tblock", T);
    w.step(24);
    const Pose start = w.body_pose("tblock");
    // Push the stem end (local x = −0.15) along the stem axis (+x local), from 2 cm behind it.
    const Eigen::Vector3d axis = T.block<3, 1>(0, 0);
    const Eigen::Vector3d c = position(start) + (-0.15 - 0.012 - 0.02) * axis;
    const double distance = 0.12;
    const PushResult r = w.push(c.x(), c.y(), axis.x(), axis.y(), distance);
    ASSERT_EQ(r.status, ActionStatus::kCompleted);
    EXPECT_NEAR(r.distance, distance, 1e-9);
    w.step(120);
    const Eigen::Vector3d moved = position(w.body_pose("tblock")) - position(start);
    const double along = moved.dot(axis), across = (moved - along * axis).norm();
    EXPECT_GT(along, 0.7 * (distance - 0.02)) << "yaw " << yaw;
    EXPECT_LT(along, distance + 0.02) << "yaw " << yaw;
    EXPECT_LT(across, 0.02) << "yaw " << yaw;
    EXPECT_LT(std::abs(test::wrap(test::yaw_of(w.body_pose("tblock")) - yaw)), 0.2);
  }
}

TEST(SimPhysics, TheFrankaPushesABoxWithItsClosedFingers) {
  const std::string yaml = R"(
name: robot_push
physics: {solver_iterations: 80}
robot: {model: franka_panda}
pusher: {body: robot, height: 0.01, speed: 0.1}
bodies:
  - name: table
    static: true
    shapes: [{type: box, size: [1.2, 1.2, 0.05], pose: {xyz: [0.45, 0, -0.025]}}]
  - name: box
    mass: 0.3
    shapes: [{type: box, size: [0.05, 0.05, 0.05], pose: {xyz: [0, 0, 0.025]}}]
    pose: {xyz: [0.5, 0.0, 0.0]}
)";
  World w = World::from_scene(parse_scene(yaml, ".", test::scene_options()), 0);
  w.step(24);
  const Eigen::Vector3d before = position(w.body_pose("box"));
  const PushResult r = w.push(0.42, 0.0, 1.0, 0.0, 0.12);
  ASSERT_EQ(r.status, ActionStatus::kCompleted);
  EXPECT_NEAR(r.distance, 0.12, 0.01);
  w.step(120);
  const Eigen::Vector3d moved = position(w.body_pose("box")) - before;
  EXPECT_GT(moved.x(), 0.05) << moved.transpose();
  EXPECT_LT(moved.x(), 0.10) << moved.transpose();
  EXPECT_LT(std::abs(moved.y()), 0.015) << moved.transpose();
  EXPECT_EQ(w.push(3.0, 0.0, 1.0, 0.0, 0.1).status, ActionStatus::kUnreachable);
  EXPECT_THROW(w.push(0.42, 0.0, 1.0, 0.0, 0.1, [] {}), std::invalid_argument);  // no step hook with the robot
}

TEST(SimPhysics, PushStepHookSeesThePushAndAThrowUndoesIt) {
  World w = load_world("push_t", 0);
  const Pose start = w.body_pose("tblock");
  const Eigen::Vector3d c = position(start) - 0.2 * start.block<3, 1>(0, 0);
  const Eigen::Vector3d d = start.block<3, 1>(0, 0);
  std::vector<double> xs;  // the T's x along the push, as a camera would see it
  const PushResult r = w.push(c.x(), c.y(), d.x(), d.y(), 0.15, [&] { xs.push_back(position(w.body_pose("tblock")).dot(d)); }, 8);
  ASSERT_EQ(r.status, ActionStatus::kCompleted);
  EXPECT_EQ(static_cast<int>(xs.size()), r.steps / 8 + 1);  // every 8th step, and once parked
  EXPECT_GT(xs.back() - xs.front(), 0.05);
  EXPECT_THROW(w.push(c.x(), c.y(), d.x(), d.y(), 0.15, [] {}, 0), std::invalid_argument);
  const WorldState before = w.save_state();
  int calls = 0;
  EXPECT_THROW(w.push(c.x(), c.y(), d.x(), d.y(), 0.15, [&] { if (++calls == 5) throw std::runtime_error("stop"); }, 8),
               std::runtime_error);
  EXPECT_EQ(w.save_state().values, before.values);  // nothing half-done
}

TEST(SimPhysics, APushThatStartsInsideAnObjectIsBlocked) {
  World w = load_world("push_t", 0);
  const Eigen::Vector3d p = position(w.body_pose("tblock"));
  const WorldState before = w.save_state();
  const PushResult r = w.push(p.x(), p.y(), 1.0, 0.0, 0.05);
  EXPECT_EQ(r.status, ActionStatus::kBlocked);
  EXPECT_EQ(w.save_state().values, before.values);
  EXPECT_THROW(w.push(0.5, 0, 0, 0, 0.1), std::invalid_argument);
  EXPECT_THROW(w.push(0.5, 0, 1, 0, std::nan("")), std::invalid_argument);
}

TEST(SimPhysics, ThousandRandomPushesStayFiniteAndOnTheBoard) {
  World w = load_world("push_t", 11);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int completed = 0;
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector3d p = position(w.body_pose("tblock"));
    const double a = M_PI * u(rng);
    const PushResult r = w.push(p.x() + 0.15 * u(rng), p.y() + 0.15 * u(rng), std::cos(a), std::sin(a), 0.03 + 0.03 * (u(rng) + 1));
    ASSERT_NE(r.status, ActionStatus::kUnstable) << "push " << i;
    completed += r.status == ActionStatus::kCompleted;
    const Pose T = w.body_pose("tblock");
    ASSERT_TRUE(T.allFinite()) << "push " << i;
    ASSERT_TRUE(w.body_velocity("tblock").allFinite());
    if (std::abs(T(0, 3) - 0.55) > 0.2 || std::abs(T(1, 3)) > 0.2 || T(2, 2) < 0.9) {
      // Off the board or tipped over: put it back (a reset, as an episode would).
      Pose reset = Pose::Identity();
      reset.block<3, 1>(0, 3) = Eigen::Vector3d(0.55, 0, 0.02);
      w.set_body_pose("tblock", reset);
    }
    ASSERT_GT(T(2, 3), -0.05) << "fell through the board at push " << i;
  }
  EXPECT_GT(completed, 500);
}

// Joint waypoints along a straight TCP line from a to b (orientation R), solved by IK.
Eigen::MatrixXd line_waypoints(const kin::RobotModel& panda, const Eigen::VectorXd& seed, const Eigen::Vector3d& a,
                               const Eigen::Vector3d& b, const Eigen::Matrix3d& R, int n) {
  Eigen::MatrixXd q(n, 7);
  Eigen::VectorXd s = seed;
  for (int i = 0; i < n; ++i) {
    Pose T = Pose::Identity();
    T.block<3, 3>(0, 0) = R;
    T.block<3, 1>(0, 3) = a + (b - a) * (n == 1 ? 1.0 : static_cast<double>(i) / (n - 1));
    const auto r = panda.ik(T, s);
    EXPECT_TRUE(r.success()) << "IK failed at " << T.block<3, 1>(0, 3).transpose();
    q.row(i) = r.q.transpose();
    s = r.q;
  }
  return q;
}

Eigen::VectorXd uniform_times(int n, double t0, double dt) {
  Eigen::VectorXd t(n);
  for (int i = 0; i < n; ++i) t[i] = t0 + dt * i;
  return t;
}

TEST(SimPhysics, FrankaGraspsTheBreadAndLiftsItWithoutSlipping) {
  const kin::RobotModel panda = test::panda();
  World w = load_world("bread_in_bowl", 2);
  w.step(24);
  const Pose bread = w.body_pose("bread");
  // Top-down grasp across the bread's 5 cm width: hand y along the bread's y.
  Eigen::Matrix3d R;
  const Eigen::Vector3d y = bread.block<3, 1>(0, 1), z(0, 0, -1);
  R << y.cross(z), y, z;
  const Eigen::Vector3d grasp = position(bread) + Eigen::Vector3d(0, 0, 0.022), above = grasp + Eigen::Vector3d(0, 0, 0.12);
  const Eigen::VectorXd q0 = w.robot_q();
  const Eigen::MatrixXd approach = line_waypoints(panda, q0, above, above, R, 1);
  Eigen::MatrixXd to_above(2, 7);
  to_above << q0.transpose(), approach.row(0);
  ASSERT_EQ(w.follow_trajectory(Eigen::Vector2d(0.0, 2.0), to_above).status, ActionStatus::kCompleted);
  const Eigen::MatrixXd down = line_waypoints(panda, approach.row(0).transpose(), above, grasp, R, 8);
  const TrajectoryResult tr = w.follow_trajectory(uniform_times(8, 0.0, 0.2), down);
  ASSERT_EQ(tr.status, ActionStatus::kCompleted);
  EXPECT_LT(tr.final_tracking_error, 0.01);
  EXPECT_LT((position(w.robot_link_pose("panda_grasptarget")) - grasp).norm(), 0.01);
  const GripperResult g = w.gripper_close(40.0, 0.8);
  EXPECT_NEAR(g.width, 0.05, 0.006) << "fingers should stop on the 5 cm bread";
  auto relative = [&] { return Pose(w.robot_link_pose("panda_grasptarget").inverse() * w.body_pose("bread")); };
  const Pose held = relative();
  const Eigen::Vector3d lift_to = grasp + Eigen::Vector3d(0, 0, 0.10);
  const Eigen::MatrixXd up = line_waypoints(panda, down.row(7).transpose(), grasp, lift_to, R, 8);
  ASSERT_EQ(w.follow_trajectory(uniform_times(8, 0.0, 0.2), up).status, ActionStatus::kCompleted);
  w.step(120);
  const double slip = (position(relative()) - position(held)).norm();
  EXPECT_LT(slip, 2e-3) << "bread slipped " << slip * 1e3 << " mm in the fingers";
  EXPECT_GT(position(w.body_pose("bread")).z() - position(bread).z(), 0.09) << "bread not lifted";
  RecordProperty("slip_mm", std::to_string(slip * 1e3));
  // Opening releases it: it falls back to the table.
  w.gripper_open(0.08, 1.0);
  w.step(240);
  EXPECT_LT(position(w.body_pose("bread")).z(), position(bread).z() + 0.01);
}

TEST(SimPhysics, FrankaPutsTheBreadInTheBowlAndTheTaskSucceeds) {
  const kin::RobotModel panda = test::panda();
  World w = load_world("bread_in_bowl", 3);
  w.step(24);
  const Pose bread = w.body_pose("bread");
  const Eigen::Vector3d bowl = position(w.body_pose("bowl"));
  Eigen::Matrix3d R;
  const Eigen::Vector3d y = bread.block<3, 1>(0, 1), z(0, 0, -1);
  R << y.cross(z), y, z;
  const Eigen::Vector3d grasp = position(bread) + Eigen::Vector3d(0, 0, 0.022), up(0, 0, 0.15);
  const Eigen::MatrixXd above = line_waypoints(panda, w.robot_q(), grasp + up, grasp + up, R, 1);
  Eigen::MatrixXd to_above(2, 7);
  to_above << w.robot_q().transpose(), above.row(0);
  w.follow_trajectory(Eigen::Vector2d(0.0, 2.0), to_above);
  const Eigen::MatrixXd down = line_waypoints(panda, above.row(0).transpose(), grasp + up, grasp, R, 6);
  w.follow_trajectory(uniform_times(6, 0.0, 0.25), down);
  w.gripper_close(40.0);
  const Eigen::MatrixXd lift = line_waypoints(panda, down.row(5).transpose(), grasp, grasp + up, R, 6);
  w.follow_trajectory(uniform_times(6, 0.0, 0.25), lift);
  // Carry it over the bowl, 12 cm above its bottom, and let go.
  const Eigen::Vector3d drop = bowl + Eigen::Vector3d(0, 0, 0.12 + 0.022);
  const Eigen::MatrixXd carry = line_waypoints(panda, lift.row(5).transpose(), grasp + up, drop, R, 10);
  EXPECT_EQ(w.follow_trajectory(uniform_times(10, 0.0, 0.25), carry).status, ActionStatus::kCompleted);
  EXPECT_FALSE(w.success().success) << "not yet released: " << w.success().message;
  w.gripper_open(0.08, 0.5);
  w.step(480);
  EXPECT_TRUE(w.success().success) << w.success().message;
}

TEST(SimPhysics, FrankaGraspsTheDrawerHandleAndPullsItOpen) {
  const kin::RobotModel panda = test::panda();
  World w = load_world("open_drawer", 1);
  const double q0 = w.joint_positions("cabinet")[0];
  const Eigen::Vector3d bar = (w.link_pose("cabinet", "drawer") * Eigen::Vector4d(-0.22, 0, 0.13, 1)).head<3>();
  const Eigen::Vector3d in = w.link_pose("cabinet", "base").block<3, 1>(0, 0);  // into the cabinet
  Eigen::Matrix3d R;  // top-down, fingers closing along the pull
  const Eigen::Vector3d z(0, 0, -1);
  R << in.cross(z), in, z;
  w.gripper_open(0.045);  // narrow enough to fit between the bar and the drawer front
  const Eigen::MatrixXd above = line_waypoints(panda, w.robot_q(), bar + Eigen::Vector3d(0, 0, 0.1), bar + Eigen::Vector3d(0, 0, 0.1), R, 1);
  Eigen::MatrixXd to_above(2, 7);
  to_above << w.robot_q().transpose(), above.row(0);
  w.follow_trajectory(Eigen::Vector2d(0.0, 2.0), to_above);
  const Eigen::MatrixXd down = line_waypoints(panda, above.row(0).transpose(), bar + Eigen::Vector3d(0, 0, 0.1), bar, R, 6);
  EXPECT_LT(w.follow_trajectory(uniform_times(6, 0.0, 0.2), down).final_tracking_error, 0.01);
  EXPECT_NEAR(w.gripper_close(40.0).width, 0.02, 2e-3) << "fingers should stop on the 2 cm bar";
  const double travel = 0.25 - q0 - 0.005;
  const Eigen::MatrixXd out = line_waypoints(panda, down.row(5).transpose(), bar, bar - travel * in, R, 11);
  const TrajectoryResult r = w.follow_trajectory(uniform_times(11, 0.0, 0.25), out);
  EXPECT_EQ(r.status, ActionStatus::kCompleted);
  EXPECT_LT(r.final_tracking_error, 0.02);
  EXPECT_GT(w.joint_positions("cabinet")[0], 0.9 * 0.25);
  EXPECT_TRUE(w.success().success) << w.success().message;
}

// Pulls a link at a point fixed on it with a force along a fixed world direction for `seconds`.
void pull(World& w, const std::string& art, const std::string& link, const Eigen::Vector3d& local_point, const Eigen::Vector3d& force,
          double seconds) {
  const int n = static_cast<int>(seconds / w.timestep());
  for (int i = 0; i < n; ++i) {
    const Pose T = w.link_pose(art, link);
    w.apply_force(art, link, force, T.block<3, 3>(0, 0) * local_point + position(T));
    w.step(1);
  }
}

TEST(SimPhysics, PullingTheOvenHandleOpensTheDoor) {
  World w = load_world("open_oven", 4);
  w.step(240);
  EXPECT_LT(std::abs(w.joint_positions("oven")[0]), 0.02) << "the door must stay closed on its own";
  EXPECT_FALSE(w.success().success);
  const Eigen::Vector3d out = -w.link_pose("oven", "base").block<3, 1>(0, 0);  // the oven's front direction
  pull(w, "oven", "door", Eigen::Vector3d(-0.072, 0, 0.19), 4.0 * out, 1.0);  // at the handle bar
  w.step(240);
  EXPECT_GT(w.joint_positions("oven")[0], 60.0 * M_PI / 180) << w.success().message;
  EXPECT_TRUE(w.success().success) << w.success().message;
}

TEST(SimPhysics, TheDrawerSlidesOutWhenPulled) {
  World w = load_world("open_drawer", 1);
  const double q0 = w.joint_positions("cabinet")[0];
  EXPECT_GE(q0, 0.05);
  EXPECT_LE(q0, 0.10);
  w.step(240);
  EXPECT_NEAR(w.joint_positions("cabinet")[0], q0, 1e-3) << "joint friction must hold the drawer";
  const Eigen::Vector3d out = -w.link_pose("cabinet", "base").block<3, 1>(0, 0);
  pull(w, "cabinet", "drawer", Eigen::Vector3d(-0.21, 0, 0.09), 6.0 * out, 1.5);
  const double q1 = w.joint_positions("cabinet")[0];
  EXPECT_GT(q1, 0.9 * 0.25) << w.success().message;
  EXPECT_LE(q1, 0.25 + 2e-3);
  EXPECT_TRUE(w.success().success) << w.success().message;
}

TEST(SimPhysics, TheDoorOpensOnlyAfterTheHandleIsTurned) {
  World w = load_world("open_door", 2);
  const Eigen::Vector3d out = -w.link_pose("door", "base").block<3, 1>(0, 0);
  // Pulling without turning the handle: the latch holds.
  pull(w, "door", "handle", Eigen::Vector3d::Zero(), 8.0 * out, 1.0);
  EXPECT_LT(w.joint_positions("door")[0], 2.0 * M_PI / 180) << "latched door moved";
  // Press the lever down, then pull.
  const int n = static_cast<int>(1.5 / w.timestep());
  for (int i = 0; i < n; ++i) {
    const Pose H = w.link_pose("door", "handle");
    w.apply_force("door", "handle", Eigen::Vector3d(0, 0, -10.0), H.block<3, 3>(0, 0) * Eigen::Vector3d(-0.10, 0.125, 0) + position(H));  // at the lever's tip
    if (i > n / 3) w.apply_force("door", "handle", 8.0 * out, position(H));
    w.step(1);
  }
  EXPECT_GT(w.joint_positions("door")[1], 0.35) << "handle not turned";
  EXPECT_GT(w.joint_positions("door")[0], 17.0 * M_PI / 180) << w.success().message;
  EXPECT_TRUE(w.success().success) << w.success().message;
}

TEST(SimPhysics, AHardPushDoesNotDriveAJointPastItsLimit) {
  // Bullet's multibody limit row drops its positional term once deeper than the split-impulse threshold;
  // the World puts a joint back within 0.02 of its limit (world.cpp, enforce_limits).
  World w = load_world("open_door", 0);
  for (int i = 0; i < static_cast<int>(1.0 / w.timestep()); ++i) {
    const Pose H = w.link_pose("door", "handle");
    w.apply_force("door", "handle", Eigen::Vector3d(0, 0, -300.0), H.block<3, 3>(0, 0) * Eigen::Vector3d(-0.10, 0.125, 0) + position(H));
    w.step(1);
    ASSERT_LE(w.joint_positions("door")[1], 1.57 + 0.02 + 1e-9) << "step " << i;
  }
  EXPECT_GT(w.joint_positions("door")[1], 1.5);  // pressed all the way, onto the limit
}

TEST(SimPhysics, SameSeedAndActionsGiveBitIdenticalStates) {
  auto run = [](World& w) {
    const Eigen::Vector3d p = position(w.body_pose("tblock"));
    w.push(p.x() - 0.2, p.y() + 0.01, 1.0, 0.05, 0.15);
    w.push(p.x() + 0.01, p.y() - 0.2, 0.02, 1.0, 0.12);
    w.step(50);
  };
  World a = load_world("push_t", 9), b = load_world("push_t", 9);
  run(a);
  run(b);
  const WorldState sa = a.save_state(), sb = b.save_state();
  ASSERT_EQ(sa.values.size(), sb.values.size());
  EXPECT_EQ(0, std::memcmp(sa.values.data(), sb.values.data(), sa.values.size() * sizeof(double)));
  // Restoring the start and replaying gives the same again, as does a fresh world.
  World c = load_world("push_t", 9);
  const WorldState start = c.save_state();
  run(c);
  c.restore_state(start);
  run(c);
  const WorldState sc = c.save_state();
  EXPECT_EQ(0, std::memcmp(sa.values.data(), sc.values.data(), sa.values.size() * sizeof(double)));
  EXPECT_GT((position(a.body_pose("tblock")) - position(load_world("push_t", 9).body_pose("tblock"))).norm(), 0.01);
}

TEST(SimPhysics, SaveRestoreCoversTheRobotAndArticulations) {
  World w = load_world("open_drawer", 3);
  const WorldState s0 = w.save_state();
  const Eigen::VectorXd q0 = w.robot_q();
  Eigen::MatrixXd q(2, 7);
  q << q0.transpose(), (q0 + Eigen::VectorXd::Constant(7, 0.1)).transpose();
  w.follow_trajectory(Eigen::Vector2d(0, 0.5), q);
  w.apply_force("cabinet", "drawer", Eigen::Vector3d(-20, 0, 0), position(w.link_pose("cabinet", "drawer")));
  w.step(60);
  const WorldState s1 = w.save_state();
  w.step(100);
  const Eigen::VectorXd j2 = w.joint_positions("cabinet"), r2 = w.robot_q();
  w.restore_state(s1);
  w.step(100);
  EXPECT_EQ(w.joint_positions("cabinet"), j2);
  EXPECT_EQ(w.robot_q(), r2);
  w.restore_state(s0);
  EXPECT_EQ(w.robot_q(), q0);
  EXPECT_DOUBLE_EQ(w.time(), 0.0);
  World other = load_world("push_t", 0);
  EXPECT_THROW(other.restore_state(s0), std::invalid_argument);
  // another seed of the same scene has the same structure: its state restores (the sampled poses with it)
  World seeded = load_world("open_drawer", 4);
  EXPECT_EQ(seeded.save_state().layout, s0.layout);
  seeded.restore_state(s0);
  EXPECT_EQ(seeded.robot_q(), q0);
  EXPECT_TRUE(seeded.link_pose("cabinet", "drawer").isApprox(w.link_pose("cabinet", "drawer"), 1e-12));
}

TEST(SimPhysics, RestoreRefusesAStateOfAnotherStructureOfTheSameSize) {
  World w = load_world("push_t", 0);
  WorldState s = w.save_state();
  ASSERT_NE(s.layout, 0u);
  s.layout ^= 1u;  // as if saved by a scene with other bodies but as many state values
  try {
    w.restore_state(s);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("another structure"), std::string::npos) << e.what();
  }
  s.layout = 0;  // unknown (a hand-built state): only the size is checked
  w.restore_state(s);
}

TEST(SimPhysics, TrajectoryInputIsChecked) {
  World w = load_world("bread_in_bowl", 0);
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(2, 7);
  EXPECT_THROW(w.follow_trajectory(Eigen::Vector3d(0, 1, 2), q), std::invalid_argument);
  EXPECT_THROW(w.follow_trajectory(Eigen::Vector2d(1, 1), q), std::invalid_argument);
  EXPECT_THROW(w.follow_trajectory(Eigen::Vector2d(0, 1), Eigen::MatrixXd::Zero(2, 6)), std::invalid_argument);
  q(1, 3) = std::nan("");
  EXPECT_THROW(w.follow_trajectory(Eigen::Vector2d(0, 1), q), std::invalid_argument);
  World pt = load_world("push_t", 0);
  EXPECT_THROW(pt.robot_q(), std::invalid_argument);
  EXPECT_THROW(w.push(0.5, 0, 1, 0, 0.1), std::invalid_argument);
}

}  // namespace
}  // namespace d2f::sim
