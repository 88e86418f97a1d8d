#include "robots/urdf.h"

#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include "core/error.h"
#include "robots/mesh.h"

namespace cylpose::robots {
namespace fs = std::filesystem;
namespace {

// urdfdom reports why a parse failed only through console_bridge; collect those messages so the
// exception can carry them. console_bridge's handler is global, hence the mutex.
class CollectingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) {
      if (!errors.empty()) errors += "; ";
      errors += text;
    }
  }
  std::string errors;
};

std::mutex& ParseMutex() {
  static std::mutex mutex;
  return mutex;
}

// Where `text` stops being well-formed UTF-8 (or holds a NUL), or npos. TinyXML, under urdfdom,
// trusts a UTF-8 lead byte's length and reads past the end of the document when the bytes that
// should follow are not there (found by fuzz/fuzz_urdf): such a document is refused first.
size_t FirstInvalidUtf8(const std::string& text) {
  const auto* s = reinterpret_cast<const unsigned char*>(text.data());
  const size_t n = text.size();
  for (size_t i = 0; i < n;) {
    const unsigned char c = s[i];
    if (c == 0) return i;
    int follow = 0;
    if (c < 0x80) {
      follow = 0;
    } else if (c >= 0xc2 && c <= 0xdf) {
      follow = 1;
    } else if (c >= 0xe0 && c <= 0xef) {
      follow = 2;
    } else if (c >= 0xf0 && c <= 0xf4) {
      follow = 3;
    } else {
      return i;
    }
    for (int k = 1; k <= follow; ++k) {
      if (i + k >= n || (s[i + k] & 0xc0) != 0x80) return i;
    }
    i += 1 + follow;
  }
  return std::string::npos;
}

urdf::ModelInterfaceSharedPtr ParseWithUrdfdom(const std::string& xml, const std::string& source) {
  if (const size_t at = FirstInvalidUtf8(xml); at != std::string::npos) {
    throw InputError(source, "robot", "not UTF-8 text (byte " + std::to_string(at) + ")");
  }
  // urdfdom 3.0 hands parts of a malformed document to printf as the format string, so a '%'
  // there reads arguments that are not there (found by fuzz/fuzz_urdf): refused, since no URDF
  // we need has one.
  if (const size_t at = xml.find('%'); at != std::string::npos) {
    throw InputError(source, "robot",
                     "'%' at byte " + std::to_string(at) +
                         " (not supported: urdfdom would pass it to printf as a format)");
  }
  CollectingHandler handler;
  urdf::ModelInterfaceSharedPtr model;
  {
    std::lock_guard<std::mutex> lock(ParseMutex());
    console_bridge::useOutputHandler(&handler);
    model = urdf::parseURDF(xml);
    console_bridge::restorePreviousOutputHandler();
  }
  // urdfdom logs some errors and carries on (a visual it cannot parse is dropped, not fatal):
  // any error it logged rejects the file.
  if (!model || !handler.errors.empty()) {
    throw InputError(source, "robot", handler.errors.empty() ? "not a valid URDF" : handler.errors);
  }
  return model;
}

Eigen::Isometry3d ToIsometry(const urdf::Pose& pose) {
  const Eigen::Quaterniond rotation(pose.rotation.w, pose.rotation.x, pose.rotation.y,
                                    pose.rotation.z);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = rotation.normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return X;
}

bool IsFinite(const Eigen::Isometry3d& X) { return X.matrix().allFinite(); }

fs::path ResolveMeshPath(const std::string& uri, const fs::path& base_dir,
                         const UrdfOptions& options, const std::string& source,
                         const std::string& element) {
  static const std::string kPackage = "package://";
  static const std::string kFile = "file://";
  std::vector<fs::path> candidates;
  if (uri.compare(0, kPackage.size(), kPackage) == 0) {
    const fs::path relative = uri.substr(kPackage.size());  // PKG/REST
    std::vector<fs::path> roots = options.package_search_path;
    // The URDF's folder and its ancestors: a package's URDF usually sits in PKG/urdf/.
    for (fs::path dir = base_dir.empty() ? fs::path(".") : base_dir;;) {
      roots.push_back(dir);
      const fs::path parent = fs::absolute(dir).parent_path();
      if (parent == fs::absolute(dir)) break;
      dir = parent;
    }
    for (const fs::path& root : roots) candidates.push_back(root / relative);
  } else if (uri.compare(0, kFile.size(), kFile) == 0) {
    candidates.push_back(uri.substr(kFile.size()));
  } else {
    const fs::path path(uri);
    candidates.push_back(path.is_absolute() || base_dir.empty() ? path : base_dir / path);
  }
  for (const fs::path& candidate : candidates) {
    std::error_code error;
    if (fs::is_regular_file(candidate, error)) return candidate;
  }
  std::string searched;
  for (size_t i = 0; i < candidates.size() && i < 4; ++i) {
    searched += (i ? ", " : "") + candidates[i].string();
  }
  if (candidates.size() > 4) searched += ", ...";
  throw InputError(source, element, "mesh '" + uri + "' not found (looked for " + searched + ")");
}

Visual ConvertVisual(const urdf::Visual& in, const fs::path& base_dir, const UrdfOptions& options,
                     const std::string& source, const std::string& element) {
  Visual out;
  out.name = in.name;
  out.paper_link = PaperLinkFromName(in.name, source, element);
  out.X_LG = ToIsometry(in.origin);
  if (!IsFinite(out.X_LG)) throw InputError(source, element, "origin is not finite");
  if (in.material) {
    out.has_rgba = true;
    out.rgba = Eigen::Vector4d(in.material->color.r, in.material->color.g, in.material->color.b,
                               in.material->color.a);
    if (!out.rgba.allFinite() || (out.rgba.array() < 0).any() || (out.rgba.array() > 1).any()) {
      throw InputError(source, element, "material colour must be 4 numbers in [0, 1]");
    }
  }
  if (!in.geometry) throw InputError(source, element, "has no geometry");
  auto require_positive = [&](double value, const char* what) {
    if (!(std::isfinite(value) && value > 0)) {
      std::ostringstream message;
      message << what << " must be a finite number > 0, got " << value;
      throw InputError(source, element, message.str());
    }
  };
  switch (in.geometry->type) {
    case urdf::Geometry::BOX: {
      const auto& box = static_cast<const urdf::Box&>(*in.geometry);
      out.type = ShapeType::kBox;
      out.box_size_m = Eigen::Vector3d(box.dim.x, box.dim.y, box.dim.z);
      for (int i = 0; i < 3; ++i) require_positive(out.box_size_m[i], "box size");
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& cylinder = static_cast<const urdf::Cylinder&>(*in.geometry);
      out.type = ShapeType::kCylinder;
      out.radius_m = cylinder.radius;
      out.length_m = cylinder.length;
      require_positive(out.radius_m, "cylinder radius");
      require_positive(out.length_m, "cylinder length");
      break;
    }
    case urdf::Geometry::SPHERE: {
      const auto& sphere = static_cast<const urdf::Sphere&>(*in.geometry);
      out.type = ShapeType::kSphere;
      out.radius_m = sphere.radius;
      require_positive(out.radius_m, "sphere radius");
      break;
    }
    case urdf::Geometry::MESH: {
      const auto& mesh = static_cast<const urdf::Mesh&>(*in.geometry);
      out.type = ShapeType::kMesh;
      const Eigen::Vector3d scale(mesh.scale.x, mesh.scale.y, mesh.scale.z);
      for (int i = 0; i < 3; ++i) require_positive(scale[i], "mesh scale");
      const fs::path path = ResolveMeshPath(mesh.filename, base_dir, options, source, element);
      out.mesh_path = path.string();
      if (options.load_meshes) {
        try {
          out.mesh = std::make_shared<const TriangleMesh>(LoadMesh(path, scale));
        } catch (const InputError& error) {
          throw InputError(source, element, error.what());
        }
      }
      break;
    }
  }
  return out;
}

Joint ConvertJoint(const urdf::Joint& in, const std::string& source) {
  const std::string element = "joint '" + in.name + "'";
  Joint out;
  out.name = in.name;
  out.parent_link = in.parent_link_name;
  out.child_link = in.child_link_name;
  out.X_PJ = ToIsometry(in.parent_to_joint_origin_transform);
  if (!IsFinite(out.X_PJ)) throw InputError(source, element, "origin is not finite");
  switch (in.type) {
    case urdf::Joint::REVOLUTE:
      out.type = JointType::kRevolute;
      break;
    case urdf::Joint::CONTINUOUS:
      out.type = JointType::kContinuous;
      break;
    case urdf::Joint::FIXED:
      out.type = JointType::kFixed;
      return out;
    case urdf::Joint::PRISMATIC:
      throw InputError(source, element,
                       "type 'prismatic' is not supported (revolute, continuous or fixed)");
    case urdf::Joint::FLOATING:
      throw InputError(source, element,
                       "type 'floating' is not supported (revolute, continuous or fixed)");
    case urdf::Joint::PLANAR:
      throw InputError(source, element,
                       "type 'planar' is not supported (revolute, continuous or fixed)");
    default:
      throw InputError(source, element, "unknown type (revolute, continuous or fixed)");
  }
  const Eigen::Vector3d axis(in.axis.x, in.axis.y, in.axis.z);
  if (!axis.allFinite() || axis.norm() < 1e-12) {
    throw InputError(source, element, "axis must be a finite non-zero vector");
  }
  out.axis = axis.normalized();
  if (out.type == JointType::kRevolute) {
    if (!in.limits) throw InputError(source, element, "revolute joint has no <limit>");
    out.lower_rad = in.limits->lower;
    out.upper_rad = in.limits->upper;
    if (!(std::isfinite(out.lower_rad) && std::isfinite(out.upper_rad) &&
          out.lower_rad <= out.upper_rad)) {
      throw InputError(source, element, "limit: need finite lower <= upper");
    }
  }
  return out;
}

// A painted paper link (2, 3, 5: the estimators tell links apart by their paint) is one link's:
// its paint on a second link would pair that link's points with the first.
void CheckPaint(const RobotDescription& robot) {
  std::map<int, std::string> link_of;  // paper link -> the link that carries its paint
  for (const Link& link : robot.links) {
    for (size_t i = 0; i < link.visuals.size(); ++i) {
      const Visual& visual = link.visuals[i];
      for (const VisualPart& part : PartsOf(visual)) {
        const int n = part.paper_link;
        if (n != 2 && n != 3 && n != 5) continue;
        const auto [it, first] = link_of.emplace(n, link.name);
        if (first || it->second == link.name) continue;
        throw InputError(robot.source,
                         "link '" + link.name + "' visual " + std::to_string(i) +
                             (visual.name.empty() ? "" : " '" + visual.name + "'"),
                         "carries paper link " + std::to_string(n) + "'s paint, which link '" +
                             it->second + "' already carries (one link per paint)");
      }
    }
  }
}

}  // namespace

const char* ToString(ShapeType type) {
  switch (type) {
    case ShapeType::kBox:
      return "box";
    case ShapeType::kCylinder:
      return "cylinder";
    case ShapeType::kSphere:
      return "sphere";
    case ShapeType::kMesh:
      return "mesh";
  }
  return "?";
}

RobotDescription ParseUrdfString(const std::string& xml, const std::string& source_name,
                                 const fs::path& base_dir, const UrdfOptions& options) {
  const urdf::ModelInterfaceSharedPtr model = ParseWithUrdfdom(xml, source_name);
  RobotDescription out;
  out.name = model->getName();
  out.source = source_name;
  if (model->getRoot()) out.root_link = model->getRoot()->name;
  // urdfdom keeps links and joints in maps, so both come out in name order.
  for (const auto& [name, link] : model->links_) {
    Link converted;
    converted.name = name;
    for (size_t i = 0; i < link->visual_array.size(); ++i) {
      const std::string element =
          "link '" + name + "' visual " + std::to_string(i) +
          (link->visual_array[i]->name.empty() ? std::string()
                                               : " '" + link->visual_array[i]->name + "'");
      converted.visuals.push_back(
          ConvertVisual(*link->visual_array[i], base_dir, options, source_name, element));
    }
    out.links.push_back(std::move(converted));
  }
  for (const auto& [name, joint] : model->joints_) {
    out.joints.push_back(ConvertJoint(*joint, source_name));
  }
  CheckPaint(out);
  return out;
}

RobotDescription ParseUrdfFile(const fs::path& path, const UrdfOptions& options) {
  std::error_code error;
  if (!fs::is_regular_file(path, error)) throw InputError(path.string(), "", "file not found");
  std::ifstream file(path, std::ios::binary);
  if (!file.is_open()) throw InputError(path.string(), "", "cannot open file");
  std::ostringstream xml;
  xml << file.rdbuf();
  return ParseUrdfString(xml.str(), path.string(), path.parent_path(), options);
}

fs::path ShippedUrdfPath(const std::string& name) {
  return fs::path(CYLPOSE_ROBOTS_DIR) / name / (name + ".urdf");
}

}  // namespace cylpose::robots
