// URDF checks shared by kin and sim (see urdf_checks.hpp).
#include "urdf_checks.hpp"

#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

namespace d2f::kin::detail {
namespace {

[[noreturn]] void invalid(const std::string& message) { throw std::invalid_argument(message); }

bool finite(const urdf::Vector3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

}  // namespace

void check_urdf_text(const std::string& xml, const std::string& origin) {
  // A small scanner of element nesting: comments, CDATA, processing instructions and declarations
  // are skipped, quoted attribute values too; "<a>" opens, "</a>" closes, "<a/>" does neither.
  int depth = 0;
  const std::size_t n = xml.size();
  auto skip_past = [&](std::size_t from, const char* end) {
    const std::size_t at = xml.find(end, from);
    return at == std::string::npos ? n : at + std::char_traits<char>::length(end);
  };
  for (std::size_t i = 0; i < n;) {
    if (xml[i] != '<') {
      ++i;
      continue;
    }
    if (xml.compare(i, 4, "<!--") == 0) {
      i = skip_past(i + 4, "-->");
    } else if (xml.compare(i, 9, "<![CDATA[") == 0) {
      i = skip_past(i + 9, "]]>");
    } else if (xml.compare(i, 2, "<?") == 0) {
      i = skip_past(i + 2, "?>");
    } else if (xml.compare(i, 2, "<!") == 0) {
      i = skip_past(i + 2, ">");
    } else if (xml.compare(i, 2, "</") == 0) {
      if (depth > 0) --depth;
      i = skip_past(i + 2, ">");
    } else {
      // An element's start tag: find its end outside quotes.
      std::size_t j = i + 1;
      char quote = 0;
      for (; j < n; ++j) {
        const char c = xml[j];
        if (quote != 0) {
          if (c == quote) quote = 0;
        } else if (c == '"' || c == '\'') {
          quote = c;
        } else if (c == '>') {
          break;
        }
      }
      const bool self_closing = j < n && j > i + 1 && xml[j - 1] == '/';
      if (!self_closing && ++depth > kMaxUrdfDepth) {
        invalid("malformed URDF (" + origin + "): elements are nested more than " + std::to_string(kMaxUrdfDepth) +
                " levels deep");
      }
      i = j + 1;
    }
  }
}

namespace {

void check_model(const urdf::ModelInterface& model, const std::string& origin);

}  // namespace

void check_urdf_model(urdf::ModelInterface& model, const std::string& origin) {
  try {
    check_model(model, origin);
  } catch (...) {
    for (auto& kv : model.links_) {
      if (!kv.second) continue;
      kv.second->child_links.clear();
      kv.second->child_joints.clear();
      kv.second->parent_joint.reset();
    }
    model.root_link_.reset();
    throw;
  }
}

namespace {

void check_model(const urdf::ModelInterface& model, const std::string& origin) {
  const std::string where = " in URDF (" + origin + ")";
  std::map<std::string, std::string> parent_of;  // child link → parent link
  for (const auto& [name, joint] : model.joints_) {
    if (!joint) continue;
    const std::string& parent = joint->parent_link_name;
    const std::string& child = joint->child_link_name;
    if (parent == child) invalid("joint '" + name + "'" + where + " has link '" + child + "' as both parent and child");
    const auto [it, fresh] = parent_of.emplace(child, parent);
    if (!fresh) {
      invalid("link '" + child + "'" + where + " is the child of two joints (parents '" + it->second + "' and '" + parent +
              "'): a URDF is a tree");
    }
    const bool moving = joint->type == urdf::Joint::REVOLUTE || joint->type == urdf::Joint::CONTINUOUS ||
                        joint->type == urdf::Joint::PRISMATIC;
    if (moving) {
      const urdf::Vector3& a = joint->axis;
      if (!finite(a) || std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z) < 1e-9) {
        std::ostringstream os;
        os << "joint '" << name << "'" << where << " has axis (" << a.x << ", " << a.y << ", " << a.z
           << "): a moving joint needs a non-zero, finite axis";
        invalid(os.str());
      }
    }
    const urdf::Pose& o = joint->parent_to_joint_origin_transform;
    if (!finite(o.position) || !std::isfinite(o.rotation.x) || !std::isfinite(o.rotation.y) ||
        !std::isfinite(o.rotation.z) || !std::isfinite(o.rotation.w)) {
      invalid("joint '" + name + "'" + where + " has an origin that is not finite");
    }
    // Finite but huge offsets sum to inf along a chain (FK would return inf).
    if (std::abs(o.position.x) > kMaxUrdfLength || std::abs(o.position.y) > kMaxUrdfLength ||
        std::abs(o.position.z) > kMaxUrdfLength) {
      std::ostringstream os;
      os << "joint '" << name << "'" << where << " has origin xyz (" << o.position.x << ", " << o.position.y << ", "
         << o.position.z << "), beyond the bound |x| <= " << kMaxUrdfLength << " m";
      invalid(os.str());
    }
    if (moving && (std::abs(joint->axis.x) > kMaxUrdfLength || std::abs(joint->axis.y) > kMaxUrdfLength ||
                   std::abs(joint->axis.z) > kMaxUrdfLength)) {
      invalid("joint '" + name + "'" + where + " has an axis with a component beyond 1000 (it is a direction)");
    }
    if (joint->limits && moving) {
      const urdf::JointLimits& l = *joint->limits;
      if (!(l.velocity > 0.0) || !std::isfinite(l.velocity)) {
        std::ostringstream os;
        os << "joint '" << name << "'" << where << " has velocity limit " << l.velocity
           << ": it must be finite and > 0 (URDF requires it; 0 is not 'unlimited')";
        invalid(os.str());
      }
      if (!(l.effort > 0.0) || !std::isfinite(l.effort)) {
        std::ostringstream os;
        os << "joint '" << name << "'" << where << " has effort limit " << l.effort
           << ": it must be finite and > 0 (URDF requires it; 0 is not 'unlimited')";
        invalid(os.str());
      }
      if (joint->type != urdf::Joint::CONTINUOUS &&
          (!(std::abs(l.lower) <= kMaxUrdfLimit) || !(std::abs(l.upper) <= kMaxUrdfLimit))) {
        std::ostringstream os;
        os << "joint '" << name << "'" << where << " has position limits [" << l.lower << ", " << l.upper
           << "]: they must be finite and within +-" << kMaxUrdfLimit;
        invalid(os.str());
      }
    }
  }
  // Each link has at most one parent now; a walk up from every link must end (no cycle).
  std::set<std::string> done;
  for (const auto& kv : parent_of) {
    std::set<std::string> path;
    for (std::string link = kv.first;;) {
      if (done.count(link)) break;
      if (!path.insert(link).second) invalid("the joints" + where + " form a cycle through link '" + link + "'");
      const auto up = parent_of.find(link);
      if (up == parent_of.end()) break;
      link = up->second;
    }
    done.insert(path.begin(), path.end());
  }
}

}  // namespace

}  // namespace d2f::kin::detail
