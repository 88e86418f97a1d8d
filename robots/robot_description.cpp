#include "robots/robot_description.h"

#include <array>
#include <cctype>
#include <map>

#include "core/error.h"

namespace cylpose::robots {

int PaperLinkFromName(const std::string& name, const std::string& source,
                      const std::string& element, const std::string& kind) {
  static const std::string kPrefix = "paper_link_";
  if (name.compare(0, kPrefix.size(), kPrefix) != 0) return 0;
  size_t end = kPrefix.size();
  while (end < name.size() && std::isdigit(static_cast<unsigned char>(name[end]))) ++end;
  if (end == kPrefix.size() || (end < name.size() && name[end] != '_')) {
    throw InputError(source, element,
                     kind + " name '" + name + "' must be paper_link_<N> or paper_link_<N>_<text>");
  }
  // At most two digits are read: a longer number is out of range anyway (and std::stoi would
  // throw on one beyond int; found by fuzz/fuzz_urdf).
  const std::string digits = name.substr(kPrefix.size(), end - kPrefix.size());
  const int number = digits.size() > 2 ? 99 : std::stoi(digits);
  if (number < 1 || number > 8) {
    throw InputError(source, element,
                     kind + " name '" + name + "': paper link number must be 1 to 8");
  }
  return number;
}

std::vector<VisualPart> PartsOf(const Visual& visual) {
  if (visual.type != ShapeType::kMesh || !visual.mesh) {
    return {{visual.paper_link, visual.rgba, {}}};
  }
  const TriangleMesh& mesh = *visual.mesh;
  std::vector<VisualPart> parts;
  std::map<std::pair<int, std::array<double, 4>>, size_t> part_of;
  for (int t = 0; t < static_cast<int>(mesh.triangles.size()); ++t) {
    const int m =
        t < static_cast<int>(mesh.triangle_material.size()) ? mesh.triangle_material[t] : -1;
    const MeshMaterial* material = m >= 0 ? &mesh.materials.at(m) : nullptr;
    VisualPart key{visual.paper_link, visual.rgba, {}};
    if (material && material->paper_link > 0) {
      key.paper_link = material->paper_link;
      if (material->has_colour) key.rgba = material->rgba;
    } else if (material && material->has_colour && !visual.has_rgba) {
      key.rgba = material->rgba;
    }
    const std::array<double, 4> rgba{key.rgba[0], key.rgba[1], key.rgba[2], key.rgba[3]};
    const auto [it, added] = part_of.emplace(std::make_pair(key.paper_link, rgba), parts.size());
    if (added) parts.push_back(key);
    parts[it->second].triangles.push_back(t);
  }
  return parts;
}

std::vector<Eigen::Vector3d> BoundsCorners(const Visual& visual) {
  Eigen::AlignedBox3d box;
  switch (visual.type) {
    case ShapeType::kBox:
      box.extend(visual.box_size_m / 2).extend(-visual.box_size_m / 2);
      break;
    case ShapeType::kCylinder:
      box.extend(Eigen::Vector3d(visual.radius_m, visual.radius_m, visual.length_m / 2));
      box.extend(-Eigen::Vector3d(visual.radius_m, visual.radius_m, visual.length_m / 2));
      break;
    case ShapeType::kSphere:
      box.extend(Eigen::Vector3d::Constant(visual.radius_m))
          .extend(Eigen::Vector3d::Constant(-visual.radius_m));
      break;
    case ShapeType::kMesh:
      if (!visual.mesh) return {};
      for (const Eigen::Vector3f& v : visual.mesh->vertices_G_m) box.extend(v.cast<double>());
      break;
  }
  std::vector<Eigen::Vector3d> corners;
  for (int c = 0; c < 8; ++c) {
    corners.push_back(box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c)));
  }
  return corners;
}

}  // namespace cylpose::robots
