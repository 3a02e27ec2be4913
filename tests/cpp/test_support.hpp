#pragma once
// Shared helpers of the C++ tests: asset paths (defined by CMake) and the fixture loader.
#include <d2f/kin/robot_model.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>

namespace d2f::test {

inline std::string robot_urdf(const std::string& name) {
  return std::string(D2F_ROBOTS_DIR) + "/" + name + "/" + name + ".urdf";
}

inline std::string fixture(const std::string& relative) { return std::string(D2F_FIXTURES_DIR) + "/" + relative; }

inline bool have_fixtures() { return std::filesystem::exists(fixture("franka_panda/fk_cases.json")); }

inline nlohmann::json load_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

template <typename M>
M to_matrix(const nlohmann::json& rows, int r, int c) {
  M m(r, c);
  for (int i = 0; i < r; ++i)
    for (int j = 0; j < c; ++j) m(i, j) = rows.at(i).at(j).get<double>();
  return m;
}

inline Eigen::VectorXd to_vector(const nlohmann::json& v) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
  for (size_t i = 0; i < v.size(); ++i) out[static_cast<Eigen::Index>(i)] = v[i].get<double>();
  return out;
}

inline kin::RobotModel panda(const std::string& tip = "panda_grasptarget") {
  return kin::RobotModel::from_urdf_file(robot_urdf("franka_panda"), "panda_link0", tip);
}

}  // namespace d2f::test

#define D2F_SKIP_WITHOUT_FIXTURES()                                                                     \
  do {                                                                                                  \
    if (!::d2f::test::have_fixtures())                                                                  \
      GTEST_SKIP() << "../shared/fixtures is absent (" D2F_FIXTURES_DIR "): fixture cases skipped"; \
  } while (false)
