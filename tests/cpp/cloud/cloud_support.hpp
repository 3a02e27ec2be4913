#pragma once
// Shared by the cloud tests: a box's visible faces as a point cloud.
#include <d2f/cloud/points.hpp>

#include <Eigen/Core>

#include <vector>

namespace d2f::test {

// Points on the visible faces (top, and the face towards the camera at -x) of a box on a table (z = 0).
inline cloud::Points box_surface(double sx, double sy, double sz, const Eigen::Vector3d& center, double step = 0.004) {
  std::vector<Eigen::Vector3d> pts;
  for (double x = -sx / 2; x <= sx / 2 + 1e-9; x += step)
    for (double y = -sy / 2; y <= sy / 2 + 1e-9; y += step) pts.emplace_back(center + Eigen::Vector3d(x, y, sz));
  for (double y = -sy / 2; y <= sy / 2 + 1e-9; y += step)
    for (double z = step; z < sz; z += step) pts.emplace_back(center + Eigen::Vector3d(-sx / 2, y, z));
  cloud::Points p(pts.size(), 3);
  for (size_t i = 0; i < pts.size(); ++i) p.row(i) = pts[i].transpose();
  return p;
}

}  // namespace d2f::test
