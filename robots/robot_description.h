#pragma once
// A robot as a URDF describes it, in plain Eigen types: what robots/urdf.h parses and what
// KinematicModel is built from. No urdfdom types here (Pinocchio's split of parser and model).

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace cylpose::robots {

// A material of a mesh file, as assimp reads it: its name and diffuse colour. A material named
// "paper_link_<N>" or "paper_link_<N>_<text>" is paper link N's paint: the triangles that use it
// carry that paint (and render in its colour) whatever the visual they belong to.
struct MeshMaterial {
  std::string name;
  int paper_link{0};  // 1-8 from the name, 0 otherwise
  Eigen::Vector4d rgba{0.5, 0.5, 0.5, 1.0};
  bool has_colour{false};  // the file gave a diffuse colour
};

// Triangles in the geometry frame G, scale already applied.
struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices_G_m;
  std::vector<Eigen::Vector3i> triangles;  // indices into vertices_G_m
  std::vector<MeshMaterial> materials;
  std::vector<int> triangle_material;  // per triangle, an index into materials
};

enum class ShapeType { kBox, kCylinder, kSphere, kMesh };

const char* ToString(ShapeType type);

// One <visual> of a link. Dimensions follow URDF: a cylinder's axis is G's z axis and the shape is
// centred on G's origin; a box is centred on G's origin with edges along G's axes.
struct Visual {
  std::string name;
  // The paper's link number 1-8, read from a visual named "paper_link_<N>" or
  // "paper_link_<N>_<anything>"; 0 for any other visual (the pedestal, a user's own meshes).
  int paper_link{0};
  ShapeType type{ShapeType::kBox};
  double radius_m{0.0};                                   // cylinder, sphere
  double length_m{0.0};                                   // cylinder
  Eigen::Vector3d box_size_m{Eigen::Vector3d::Zero()};    // box: full edge lengths
  std::shared_ptr<const TriangleMesh> mesh;               // mesh: loaded, scaled
  std::string mesh_path;                                  // mesh: the resolved file
  Eigen::Vector4d rgba{0.5, 0.5, 0.5, 1.0};               // URDF material colour, grey if none
  bool has_rgba{false};                                   // the URDF gave the colour
  Eigen::Isometry3d X_LG{Eigen::Isometry3d::Identity()};  // link from geometry
};

// The paint and colour of each part of a visual: a primitive is one part; a mesh's triangles
// are grouped by the paper link they carry (a material's, else the visual's own) and colour (a
// paper-link material's own; else the URDF's, else the mesh material's, else grey).
struct VisualPart {
  int paper_link{0};
  Eigen::Vector4d rgba{0.5, 0.5, 0.5, 1.0};
  std::vector<int> triangles;  // a mesh's triangles in this part; empty for a primitive
};
std::vector<VisualPart> PartsOf(const Visual& visual);

// The eight corners of the visual's bounding box in G (a mesh's vertices' bounds; none for a
// mesh not loaded).
std::vector<Eigen::Vector3d> BoundsCorners(const Visual& visual);

// "paper_link_<N>" or "paper_link_<N>_<anything>" -> N in 1..8; any other name -> 0. Throws
// InputError(source, element, ...) for a paper_link_ name that is not of that form.
int PaperLinkFromName(const std::string& name, const std::string& source,
                      const std::string& element, const std::string& kind = "visual");

struct Link {
  std::string name;
  std::vector<Visual> visuals;
};

enum class JointType { kRevolute, kContinuous, kFixed };

struct Joint {
  std::string name;
  JointType type{JointType::kFixed};
  std::string parent_link;
  std::string child_link;
  // Parent link frame P to joint frame J at zero angle; the child frame is J rotated about `axis`.
  Eigen::Isometry3d X_PJ{Eigen::Isometry3d::Identity()};
  Eigen::Vector3d axis{Eigen::Vector3d::UnitZ()};  // unit, in J
  double lower_rad{0.0};                           // revolute only; continuous joints have none
  double upper_rad{0.0};
};

struct RobotDescription {
  std::string name;
  std::string source;  // file path, or the name given to a string, for messages
  std::string root_link;
  std::vector<Link> links;
  std::vector<Joint> joints;
};

}  // namespace cylpose::robots
