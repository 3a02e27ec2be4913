// Triangles of the primitives (for the renderer) and OBJ reading (for meshes).
#include "internal.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace d2f::sim::detail {
namespace {

constexpr int kSegments = 64;  // around a circle: chord error r(1 − cos(π/64)) = 0.0012 r

void add_quad(TriMesh& m, int a, int b, int c, int d) {
  m.triangles.push_back({a, b, c});
  m.triangles.push_back({a, c, d});
}

int add_vertex(TriMesh& m, double x, double y, double z) {
  m.vertices.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
  return static_cast<int>(m.vertices.size()) - 1;
}

TriMesh box(const Eigen::Vector3d& size) {
  TriMesh m;
  const Eigen::Vector3d h = size / 2;
  for (int i = 0; i < 8; ++i) add_vertex(m, (i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z());
  add_quad(m, 0, 2, 3, 1);  // −z
  add_quad(m, 4, 5, 7, 6);  // +z
  add_quad(m, 0, 1, 5, 4);  // −y
  add_quad(m, 2, 6, 7, 3);  // +y
  add_quad(m, 0, 4, 6, 2);  // −x
  add_quad(m, 1, 3, 7, 5);  // +x
  return m;
}

// A surface of revolution about z through the profile (radius, z) points, closed at both ends.
TriMesh revolve(const std::vector<std::pair<double, double>>& profile) {
  TriMesh m;
  const int rings = static_cast<int>(profile.size());
  for (const auto& [r, z] : profile) {
    for (int s = 0; s < kSegments; ++s) {
      const double a = 2.0 * M_PI * s / kSegments;
      add_vertex(m, r * std::cos(a), r * std::sin(a), z);
    }
  }
  for (int i = 0; i + 1 < rings; ++i) {
    for (int s = 0; s < kSegments; ++s) {
      const int a = i * kSegments + s, b = i * kSegments + (s + 1) % kSegments;
      add_quad(m, a, b, b + kSegments, a + kSegments);
    }
  }
  const int bottom = add_vertex(m, 0, 0, profile.front().second);
  const int top = add_vertex(m, 0, 0, profile.back().second);
  for (int s = 0; s < kSegments; ++s) {
    m.triangles.push_back({bottom, (s + 1) % kSegments, s});
    const int o = (rings - 1) * kSegments;
    m.triangles.push_back({top, o + s, o + (s + 1) % kSegments});
  }
  return m;
}

std::vector<std::pair<double, double>> hemisphere(double r, double z0, int sign, int steps) {
  std::vector<std::pair<double, double>> p;
  for (int i = 0; i <= steps; ++i) {
    const double a = 0.5 * M_PI * i / steps;  // 0 at the equator
    p.emplace_back(r * std::cos(a), z0 + sign * r * std::sin(a));
  }
  return p;
}

}  // namespace

void TriMesh::append(const TriMesh& other, const Pose& T) {
  const int offset = static_cast<int>(vertices.size());
  const Eigen::Matrix3f R = T.block<3, 3>(0, 0).cast<float>();
  const Eigen::Vector3f t = T.block<3, 1>(0, 3).cast<float>();
  for (const auto& v : other.vertices) vertices.push_back(R * v + t);
  for (const auto& tri : other.triangles) triangles.push_back({tri[0] + offset, tri[1] + offset, tri[2] + offset});
}

TriMesh tessellate(const Shape& s) {
  switch (s.type) {
    case ShapeType::kBox:
      return box(s.size);
    case ShapeType::kCylinder:
      return revolve({{s.radius, -s.length / 2}, {s.radius, s.length / 2}});
    case ShapeType::kSphere: {
      auto low = hemisphere(s.radius, 0.0, -1, kSegments / 4);
      std::vector<std::pair<double, double>> p(low.rbegin(), low.rend() - 1);
      for (auto& q : hemisphere(s.radius, 0.0, 1, kSegments / 4)) p.push_back(q);
      p.front().first = p.back().first = 0.0;
      return revolve(p);
    }
    case ShapeType::kCapsule: {
      auto low = hemisphere(s.radius, -s.length / 2, -1, kSegments / 4);
      std::vector<std::pair<double, double>> p(low.rbegin(), low.rend());
      for (auto& q : hemisphere(s.radius, s.length / 2, 1, kSegments / 4)) p.push_back(q);
      return revolve(p);
    }
    case ShapeType::kMesh:
      return load_obj(s.mesh_file, s.mesh_scale).mesh;
  }
  return {};
}

ObjParts load_obj(const std::string& path, const Eigen::Vector3d& scale) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("mesh file \"" + path + "\" cannot be read");
  ObjParts out;
  std::vector<Eigen::Vector3d> v;
  std::vector<std::vector<int>> part_vertices(1);
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "v") {
      Eigen::Vector3d p;
      if (!(ls >> p.x() >> p.y() >> p.z())) throw std::invalid_argument(path + ":" + std::to_string(lineno) + ": bad vertex");
      v.push_back(p.cwiseProduct(scale));
    } else if (tag == "o" || tag == "g") {
      if (!part_vertices.back().empty()) part_vertices.emplace_back();
    } else if (tag == "f") {
      std::vector<int> idx;
      std::string tok;
      while (ls >> tok) {
        int i = std::stoi(tok.substr(0, tok.find('/')));
        i = i < 0 ? static_cast<int>(v.size()) + i : i - 1;
        if (i < 0 || i >= static_cast<int>(v.size()))
          throw std::invalid_argument(path + ":" + std::to_string(lineno) + ": face index out of range");
        idx.push_back(i);
      }
      if (idx.size() < 3) throw std::invalid_argument(path + ":" + std::to_string(lineno) + ": face with fewer than 3 vertices");
      for (std::size_t k = 1; k + 1 < idx.size(); ++k) out.mesh.triangles.push_back({idx[0], idx[k], idx[k + 1]});
      for (int i : idx) part_vertices.back().push_back(i);
    }
  }
  if (out.mesh.triangles.empty()) throw std::invalid_argument("mesh file \"" + path + "\" has no faces");
  for (const auto& p : v) out.mesh.vertices.push_back(p.cast<float>());
  for (const auto& pv : part_vertices) {
    if (pv.empty()) continue;
    std::vector<Eigen::Vector3d> hull;
    for (int i : pv) hull.push_back(v[i]);
    out.hulls.push_back(hull);
  }
  return out;
}

double shape_volume(const Shape& s) {
  switch (s.type) {
    case ShapeType::kBox: return s.size.prod();
    case ShapeType::kCylinder: return M_PI * s.radius * s.radius * s.length;
    case ShapeType::kSphere: return 4.0 / 3.0 * M_PI * std::pow(s.radius, 3);
    case ShapeType::kCapsule: return M_PI * s.radius * s.radius * s.length + 4.0 / 3.0 * M_PI * std::pow(s.radius, 3);
    case ShapeType::kMesh: {
      const TriMesh m = load_obj(s.mesh_file, s.mesh_scale).mesh;
      Eigen::Vector3f lo = m.vertices[0], hi = m.vertices[0];
      for (const auto& p : m.vertices) { lo = lo.cwiseMin(p); hi = hi.cwiseMax(p); }
      return std::max(1e-9, static_cast<double>((hi - lo).prod()));
    }
  }
  return 0.0;
}

}  // namespace d2f::sim::detail
