// Parsing: file and string entry points, mesh resolution, and the message of every bad input.
#include "robots/urdf.h"

#include <fstream>
#include <random>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "robots/kinematic_model.h"
#include "tests/support/temp_dir.h"

namespace cylpose::robots {
namespace {
namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

std::string ReadFile(const fs::path& path) {
  std::ifstream file(path);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

void WriteFile(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

using cylpose::testing::TestDir;

// The InputError message of `f`, or a failure if it does not throw one.
template <typename F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const InputError& error) {
    return error.what();
  }
  ADD_FAILURE() << "no InputError thrown";
  return "";
}

std::string Robot(const std::string& body) { return "<robot name=\"r\">" + body + "</robot>"; }

TEST(UrdfFile, FileAndStringGiveTheSameModel) {
  const fs::path path = ShippedUrdfPath("ur5");
  const KinematicModel from_file(ParseUrdfFile(path));
  const KinematicModel from_string(ParseUrdfString(ReadFile(path), "ur5 string"));
  EXPECT_EQ(from_file.name(), "ur5");
  EXPECT_EQ(from_string.name(), "ur5");
  EXPECT_EQ(from_file.source(), path.string());
  EXPECT_EQ(from_string.source(), "ur5 string");
  EXPECT_EQ(from_file.joint_names(), from_string.joint_names());
  EXPECT_EQ(from_file.lower_limits_rad(), from_string.lower_limits_rad());
  EXPECT_EQ(from_file.upper_limits_rad(), from_string.upper_limits_rad());
  ASSERT_EQ(from_file.num_links(), from_string.num_links());
  ASSERT_EQ(from_file.visuals().size(), from_string.visuals().size());
  for (size_t i = 0; i < from_file.visuals().size(); ++i) {
    const Visual& a = from_file.visuals()[i].visual;
    const Visual& b = from_string.visuals()[i].visual;
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.paper_link, b.paper_link);
    EXPECT_EQ(a.type, b.type);
    EXPECT_EQ(a.radius_m, b.radius_m);
    EXPECT_EQ(a.length_m, b.length_m);
    EXPECT_EQ(a.box_size_m, b.box_size_m);
    EXPECT_EQ(a.rgba, b.rgba);
  }
  // Same numbers in, same arithmetic: the poses must agree bit for bit.
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = Eigen::VectorXd::NullaryExpr(
        6, [&] { return std::uniform_real_distribution<double>(-3, 3)(rng); });
    const auto a = from_file.PosedVisuals(q);
    const auto b = from_string.PosedVisuals(q);
    for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].X_BG.matrix(), b[i].X_BG.matrix());
  }
}

TEST(UrdfErrors, MissingFile) {
  EXPECT_EQ(ErrorOf([] { ParseUrdfFile("/nonexistent/robot.urdf"); }),
            "/nonexistent/robot.urdf: file not found");
}

TEST(UrdfErrors, MalformedXmlNamesTheSource) {
  const std::string message =
      ErrorOf([] { ParseUrdfString("<robot name=\"r\"><link name=\"a\">", "broken.urdf"); });
  EXPECT_THAT(message, HasSubstr("broken.urdf: robot: "));
  EXPECT_GT(message.size(), std::string("broken.urdf: robot: ").size());  // says what is wrong
}

// Bytes that are not UTF-8 are refused before TinyXML sees them (it read past the end of such a
// document; fuzz/fuzz_urdf); UTF-8 itself, here in a comment and a name, is fine.
TEST(UrdfErrors, TextThatIsNotUtf8IsRefusedWithItsPosition) {
  const std::string robot = "<robot name=\"r\"><link name=\"a\"/></robot>";
  EXPECT_EQ(ErrorOf([&] { ParseUrdfString(robot + "\xf0\xff", "bytes.urdf"); }),
            "bytes.urdf: robot: not UTF-8 text (byte " + std::to_string(robot.size()) + ")");
  EXPECT_THAT(ErrorOf([&] { ParseUrdfString(robot + std::string(1, '\0'), "nul.urdf"); }),
              HasSubstr("not UTF-8 text"));
  EXPECT_THAT(ErrorOf([&] { ParseUrdfString(robot + "\xe2\x82", "cut.urdf"); }),
              HasSubstr("not UTF-8 text"));
  EXPECT_NO_THROW(
      ParseUrdfString("<robot name=\"r\xc3\xa9\"><!-- \xe2\x82\xac --><link name=\"a\"/></robot>"));
}

// urdfdom logs parts of a malformed document through printf as the format: a '%' is refused
// before it gets there (fuzz/fuzz_urdf found "%s" in a broken cylinder crash it).
TEST(UrdfErrors, APercentSignIsRefusedBeforeUrdfdomFormatsIt) {
  const std::string xml =
      "<robot name=\"r\"><link name=\"a\"><visual><geometry>"
      "<cylinder radius=\"\" length=\"%s%s\"/></geometry></visual></link></robot>";
  EXPECT_EQ(ErrorOf([&] { ParseUrdfString(xml, "p.urdf"); }),
            "p.urdf: robot: '%' at byte " + std::to_string(xml.find('%')) +
                " (not supported: urdfdom would pass it to printf as a format)");
}

TEST(UrdfErrors, PaperLinkNumberOutOfRangeEvenBeyondAnInt) {
  for (const char* number : {"9", "0", "99999999999999999999"}) {
    const std::string xml =
        std::string("<robot name=\"r\"><link name=\"a\"><visual name=\"paper_link_") + number +
        "\"><geometry><box size=\"1 1 1\"/></geometry></visual></link></robot>";
    EXPECT_THAT(ErrorOf([&] { ParseUrdfString(xml, "n.urdf"); }),
                HasSubstr("paper link number must be 1 to 8"))
        << number;
  }
}

TEST(UrdfErrors, MalformedXmlInAFileNamesTheFile) {
  const fs::path path = TestDir() / "bad.urdf";
  WriteFile(path, "this is not xml <<<");
  EXPECT_THAT(ErrorOf([&] { ParseUrdfFile(path); }), HasSubstr(path.string() + ": robot: "));
}

TEST(UrdfErrors, PrismaticJointIsRejectedByName) {
  const std::string xml = Robot(
      "<link name=\"a\"/><link name=\"b\"/>"
      "<joint name=\"slider\" type=\"prismatic\"><parent link=\"a\"/><child link=\"b\"/>"
      "<limit lower=\"0\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>");
  EXPECT_EQ(ErrorOf([&] { ParseUrdfString(xml, "p.urdf"); }),
            "p.urdf: joint 'slider': type 'prismatic' is not supported (revolute, continuous or "
            "fixed)");
}

TEST(UrdfErrors, FloatingJointIsRejectedByName) {
  const std::string xml = Robot(
      "<link name=\"a\"/><link name=\"b\"/>"
      "<joint name=\"free\" type=\"floating\"><parent link=\"a\"/><child link=\"b\"/></joint>");
  EXPECT_THAT(ErrorOf([&] { ParseUrdfString(xml, "f.urdf"); }),
              AllOf(HasSubstr("f.urdf: joint 'free'"), HasSubstr("floating")));
}

TEST(UrdfErrors, MissingParentLinkNamesJointAndLink) {
  const std::string xml = Robot(
      "<link name=\"b\"/>"
      "<joint name=\"j\" type=\"fixed\"><parent link=\"ghost\"/><child link=\"b\"/></joint>");
  EXPECT_THAT(ErrorOf([&] { ParseUrdfString(xml, "m.urdf"); }),
              AllOf(HasSubstr("m.urdf: robot: "), HasSubstr("ghost"), HasSubstr("j")));
}

TEST(UrdfErrors, MissingParentLinkInAHandBuiltDescription) {
  RobotDescription description;
  description.source = "hand";
  description.links = {{"b", {}}};
  Joint joint;
  joint.name = "j";
  joint.parent_link = "ghost";
  joint.child_link = "b";
  description.joints = {joint};
  EXPECT_EQ(ErrorOf([&] { KinematicModel model(description); }),
            "hand: joint 'j': parent link 'ghost' does not exist");
}

TEST(UrdfErrors, RevoluteJointWithoutLimitsOrWithBadAxis) {
  const std::string no_limit = Robot(
      "<link name=\"a\"/><link name=\"b\"/>"
      "<joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/></joint>");
  EXPECT_THAT(ErrorOf([&] { ParseUrdfString(no_limit, "l.urdf"); }), HasSubstr("l.urdf: "));
  const std::string zero_axis = Robot(
      "<link name=\"a\"/><link name=\"b\"/>"
      "<joint name=\"j\" type=\"continuous\"><parent link=\"a\"/><child link=\"b\"/>"
      "<axis xyz=\"0 0 0\"/></joint>");
  EXPECT_EQ(ErrorOf([&] { ParseUrdfString(zero_axis, "z.urdf"); }),
            "z.urdf: joint 'j': axis must be a finite non-zero vector");
}

TEST(UrdfErrors, MissingMeshNamesLinkVisualAndFile) {
  const fs::path dir = TestDir();
  const std::string xml = Robot(
      "<link name=\"a\"><visual name=\"shell\"><geometry><mesh filename=\"meshes/missing.stl\"/>"
      "</geometry></visual></link>");
  WriteFile(dir / "r.urdf", xml);
  EXPECT_THAT(ErrorOf([&] { ParseUrdfFile(dir / "r.urdf"); }),
              AllOf(HasSubstr((dir / "r.urdf").string() + ": link 'a' visual 0 'shell': mesh "
                                                          "'meshes/missing.stl' not found"),
                    HasSubstr((dir / "meshes/missing.stl").string())));
}

TEST(UrdfErrors, UnreadableMeshNamesTheVisual) {
  const fs::path dir = TestDir();
  WriteFile(dir / "junk.stl", "solid nothing\nendsolid nothing\n");
  const std::string xml = Robot(
      "<link name=\"a\"><visual><geometry><mesh filename=\"junk.stl\"/></geometry></visual>"
      "</link>");
  EXPECT_THAT(ErrorOf([&] { ParseUrdfString(xml, "u.urdf", dir); }),
              AllOf(HasSubstr("u.urdf: link 'a' visual 0: "), HasSubstr("junk.stl")));
}

TEST(UrdfErrors, BadDimensionsAndPaperLinkNames) {
  EXPECT_EQ(ErrorOf([] {
              ParseUrdfString(Robot("<link name=\"a\"><visual><geometry><cylinder radius=\"-1\" "
                                    "length=\"1\"/></geometry></visual></link>"),
                              "c.urdf");
            }),
            "c.urdf: link 'a' visual 0: cylinder radius must be a finite number > 0, got -1");
  EXPECT_EQ(ErrorOf([] {
              ParseUrdfString(Robot("<link name=\"a\"><visual name=\"paper_link_9\"><geometry>"
                                    "<sphere radius=\"1\"/></geometry></visual></link>"),
                              "n.urdf");
            }),
            "n.urdf: link 'a' visual 0 'paper_link_9': visual name 'paper_link_9': paper link "
            "number must be 1 to 8");
}

// urdfdom drops a visual whose numbers it cannot read and carries on; cylpose must not.
TEST(UrdfErrors, UnparsableNumbersAreNotSilentlyDropped) {
  EXPECT_THAT(ErrorOf([] {
                ParseUrdfString(Robot("<link name=\"a\"><visual><geometry><box size=\"1 nan 1\"/>"
                                      "</geometry></visual></link>"),
                                "nan.urdf");
              }),
              AllOf(HasSubstr("nan.urdf: robot: "), HasSubstr("[nan]"), HasSubstr("Link [a]")));
  EXPECT_THAT(ErrorOf([] {
                ParseUrdfString(Robot("<link name=\"a\"><visual><origin xyz=\"0 0 1e999\"/>"
                                      "<geometry><box size=\"1 1 1\"/></geometry></visual></link>"),
                                "inf.urdf");
              }),
              AllOf(HasSubstr("inf.urdf: robot: "), HasSubstr("[1e999]")));
}

TEST(JointVectorErrors, WrongSizeAndNonFinite) {
  const KinematicModel model(ParseUrdfFile(ShippedUrdfPath("ur5")));
  EXPECT_EQ(ErrorOf([&] { model.LinkPoses(Eigen::VectorXd::Zero(5)); }),
            "ur5: joint vector: has 5 entries, the model has 6 movable joints");
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  q[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(ErrorOf([&] { model.PosedVisuals(q); }),
            "ur5: joint vector: entry 2 (elbow_joint) is not finite");
  q[2] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(ErrorOf([&] { model.WithinLimits(q); }),
            "ur5: joint vector: entry 2 (elbow_joint) is not finite");
}

TEST(JointLimits, WithinLimitsChecksEachJoint) {
  const KinematicModel model(ParseUrdfFile(ShippedUrdfPath("ur5")));
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  EXPECT_TRUE(model.WithinLimits(q));
  q[4] = 6.3;  // just past 2 pi
  EXPECT_FALSE(model.WithinLimits(q));
}

// A unit cube as ASCII STL, 12 triangles, corners at 0 and 1.
std::string CubeStl() {
  const int faces[6][4][3] = {
      {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {{0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}},
      {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}}, {{0, 1, 0}, {1, 1, 0}, {1, 1, 1}, {0, 1, 1}},
      {{0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}}, {{1, 0, 0}, {1, 1, 0}, {1, 1, 1}, {1, 0, 1}}};
  std::ostringstream stl;
  stl << "solid cube\n";
  for (const auto& f : faces) {
    const int order[2][3] = {{0, 1, 2}, {0, 2, 3}};
    for (const auto& tri : order) {
      stl << "facet normal 0 0 0\nouter loop\n";
      for (int k : tri) stl << "vertex " << f[k][0] << " " << f[k][1] << " " << f[k][2] << "\n";
      stl << "endloop\nendfacet\n";
    }
  }
  stl << "endsolid cube\n";
  return stl.str();
}

TEST(UrdfMeshes, RelativeAndPackagePathsLoadWithScale) {
  const fs::path dir = TestDir();
  WriteFile(dir / "my_robot/meshes/cube.stl", CubeStl());
  const std::string xml = Robot(
      "<link name=\"a\">"
      "<visual name=\"relative\"><origin xyz=\"1 0 0\"/><geometry>"
      "<mesh filename=\"../meshes/cube.stl\" scale=\"0.1 0.2 0.3\"/></geometry></visual>"
      "<visual name=\"package\"><geometry>"
      "<mesh filename=\"package://my_robot/meshes/cube.stl\"/></geometry></visual>"
      "</link>");
  WriteFile(dir / "my_robot/urdf/r.urdf", xml);
  const RobotDescription description = ParseUrdfFile(dir / "my_robot/urdf/r.urdf");
  ASSERT_EQ(description.links.size(), 1u);
  ASSERT_EQ(description.links[0].visuals.size(), 2u);
  for (const Visual& visual : description.links[0].visuals) {
    EXPECT_EQ(visual.type, ShapeType::kMesh);
    ASSERT_NE(visual.mesh, nullptr);
    EXPECT_EQ(visual.mesh->triangles.size(), 12u);
    EXPECT_TRUE(fs::equivalent(visual.mesh_path, dir / "my_robot/meshes/cube.stl"));
  }
  // The scaled cube's bounding box, exactly representable in float up to rounding of 0.1 etc.
  Eigen::Vector3f max_corner = Eigen::Vector3f::Constant(-1);
  for (const auto& v : description.links[0].visuals[0].mesh->vertices_G_m) {
    max_corner = max_corner.cwiseMax(v);
  }
  EXPECT_TRUE(max_corner.isApprox(Eigen::Vector3f(0.1f, 0.2f, 0.3f), 1e-6f));

  // The model poses mesh visuals like any other.
  const KinematicModel model(description);
  const auto posed = model.PosedVisuals(Eigen::VectorXd::Zero(0));
  EXPECT_TRUE(posed[0].X_BG.translation().isApprox(Eigen::Vector3d(1, 0, 0)));
}

TEST(UrdfMeshes, PackageSearchPathIsSearchedFirst) {
  const fs::path dir = TestDir();
  WriteFile(dir / "elsewhere/pkg/cube.stl", CubeStl());
  const std::string xml = Robot(
      "<link name=\"a\"><visual><geometry><mesh filename=\"package://pkg/cube.stl\"/></geometry>"
      "</visual></link>");
  EXPECT_THAT(ErrorOf([&] { ParseUrdfString(xml, "s.urdf", dir); }), HasSubstr("not found"));
  UrdfOptions options;
  options.package_search_path = {dir / "elsewhere"};
  const RobotDescription description = ParseUrdfString(xml, "s.urdf", dir, options);
  EXPECT_TRUE(
      fs::equivalent(description.links[0].visuals[0].mesh_path, dir / "elsewhere/pkg/cube.stl"));
}

}  // namespace
}  // namespace cylpose::robots
