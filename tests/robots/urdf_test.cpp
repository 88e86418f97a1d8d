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

// Both entry points against a description written out by hand: every field the parser fills,
// each with a value that would show a swapped axis, a lost rpy term, degrees read as radians or
// the wrong folder for a relative mesh. (Comparing the two parses with each other proved only
// that one code path agrees with itself.)
TEST(UrdfFile, FileAndStringGiveTheDescriptionTheUrdfStates) {
  const fs::path dir = TestDir();
  WriteFile(dir / "meshes/cube.stl", CubeStl());
  const std::string xml = R"(<robot name="two">
  <material name="red"><color rgba="0.8 0.1 0.1 1"/></material>
  <link name="base">
    <visual name="paper_link_1_housing">
      <origin xyz="0.1 0.2 0.3" rpy="0 0 1.5707963267948966"/>
      <geometry><cylinder radius="0.05" length="0.4"/></geometry>
      <material name="red"/>
    </visual>
  </link>
  <link name="arm">
    <visual><geometry><box size="0.1 0.2 0.3"/></geometry></visual>
    <visual name="tool"><geometry><mesh filename="meshes/cube.stl" scale="2 2 2"/></geometry></visual>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.5" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="2.5" effort="1" velocity="1"/>
  </joint>
</robot>
)";
  WriteFile(dir / "two.urdf", xml);
  const RobotDescription from_file = ParseUrdfFile(dir / "two.urdf");
  const RobotDescription from_string = ParseUrdfString(xml, "two string", dir);
  EXPECT_EQ(from_file.source, (dir / "two.urdf").string());
  EXPECT_EQ(from_string.source, "two string");
  for (const RobotDescription* d : {&from_file, &from_string}) {
    EXPECT_EQ(d->name, "two");
    EXPECT_EQ(d->root_link, "base");
    ASSERT_EQ(d->links.size(), 2u);
    const Link& base = d->links[0].name == "base" ? d->links[0] : d->links[1];
    const Link& arm = d->links[0].name == "base" ? d->links[1] : d->links[0];
    ASSERT_EQ(base.visuals.size(), 1u);
    const Visual& c = base.visuals[0];
    EXPECT_EQ(c.paper_link, 1);
    EXPECT_EQ(c.type, ShapeType::kCylinder);
    EXPECT_DOUBLE_EQ(c.radius_m, 0.05);
    EXPECT_DOUBLE_EQ(c.length_m, 0.4);
    EXPECT_TRUE(c.rgba.isApprox(Eigen::Vector4d(0.8, 0.1, 0.1, 1), 1e-6));
    EXPECT_TRUE(c.X_LG.translation().isApprox(Eigen::Vector3d(0.1, 0.2, 0.3), 1e-12));
    // rpy = (0, 0, pi/2): x goes to y.
    EXPECT_TRUE(
        (c.X_LG.linear() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-9));
    ASSERT_EQ(arm.visuals.size(), 2u);
    EXPECT_EQ(arm.visuals[0].type, ShapeType::kBox);
    EXPECT_EQ(arm.visuals[0].paper_link, 0);
    EXPECT_EQ(arm.visuals[0].box_size_m, Eigen::Vector3d(0.1, 0.2, 0.3));
    EXPECT_EQ(arm.visuals[0].rgba, Eigen::Vector4d(0.5, 0.5, 0.5, 1.0));  // no material: grey
    const Visual& mesh = arm.visuals[1];
    EXPECT_EQ(mesh.type, ShapeType::kMesh);
    EXPECT_TRUE(fs::equivalent(mesh.mesh_path, dir / "meshes/cube.stl"));
    ASSERT_TRUE(mesh.mesh);
    EXPECT_EQ(mesh.mesh->triangles.size(), 12u);
    Eigen::Vector3f most = Eigen::Vector3f::Zero();
    for (const Eigen::Vector3f& v : mesh.mesh->vertices_G_m) most = most.cwiseMax(v);
    EXPECT_EQ(most, Eigen::Vector3f(2, 2, 2));  // the unit cube scaled by 2
    ASSERT_EQ(d->joints.size(), 1u);
    const Joint& j = d->joints[0];
    EXPECT_EQ(j.name, "j1");
    EXPECT_EQ(j.type, JointType::kRevolute);
    EXPECT_EQ(j.parent_link, "base");
    EXPECT_EQ(j.child_link, "arm");
    EXPECT_EQ(j.axis, Eigen::Vector3d(0, 1, 0));
    EXPECT_DOUBLE_EQ(j.lower_rad, -1.5);
    EXPECT_DOUBLE_EQ(j.upper_rad, 2.5);
    EXPECT_TRUE(j.X_PJ.translation().isApprox(Eigen::Vector3d(0, 0, 0.5), 1e-12));
    // rpy = (pi/2, 0, 0): y goes to z.
    EXPECT_TRUE(
        (j.X_PJ.linear() * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitZ(), 1e-9));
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

// One painted paper link's paint on two links would pair the second link's points with the
// first: refused, naming the second link's visual and the first link.
TEST(UrdfErrors, OnePaintOnTwoLinksNamesBoth) {
  EXPECT_EQ(ErrorOf([] {
              ParseUrdfString(
                  Robot("<link name=\"a\"><visual name=\"paper_link_3_tube\"><geometry>"
                        "<sphere radius=\"1\"/></geometry></visual></link>"
                        "<link name=\"b\"><visual name=\"paper_link_3_more\"><geometry>"
                        "<sphere radius=\"1\"/></geometry></visual></link>"
                        "<joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/>"
                        "</joint>"),
                  "p.urdf");
            }),
            "p.urdf: link 'b' visual 0 'paper_link_3_more': carries paper link 3's paint, which "
            "link 'a' already carries (one link per paint)");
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

// Every joint, both sides, against limits that differ per joint (the UR5's are all +-2 pi, which
// would not show a check that read one joint's limits for another, or only the upper one).
TEST(JointLimits, WithinLimitsChecksEachJointOnBothSides) {
  std::string body = "<link name=\"l0\"/>";
  for (int j = 1; j <= 3; ++j) {
    body += "<link name=\"l" + std::to_string(j) + "\"/><joint name=\"j" + std::to_string(j) +
            "\" type=\"revolute\"><parent link=\"l" + std::to_string(j - 1) +
            "\"/><child link=\"l" + std::to_string(j) + "\"/><limit lower=\"" +
            std::to_string(-0.5 * j) + "\" upper=\"" + std::to_string(0.25 * j) +
            "\" effort=\"1\" velocity=\"1\"/></joint>";
  }
  // A continuous joint has no limits.
  body +=
      "<link name=\"l4\"/><joint name=\"j4\" type=\"continuous\"><parent link=\"l3\"/>"
      "<child link=\"l4\"/></joint>";
  const KinematicModel model(ParseUrdfString(Robot(body), "limits.urdf"));
  ASSERT_EQ(model.num_joints(), 4);
  const Eigen::VectorXd lower = model.lower_limits_rad(), upper = model.upper_limits_rad();
  Eigen::VectorXd q = Eigen::VectorXd::Zero(4);
  EXPECT_TRUE(model.WithinLimits(q));
  for (int j = 0; j < 3; ++j) {
    const double lo = -0.5 * (j + 1), hi = 0.25 * (j + 1);
    EXPECT_DOUBLE_EQ(lower[j], lo);
    EXPECT_DOUBLE_EQ(upper[j], hi);
    for (const auto& [value, inside] : std::vector<std::pair<double, bool>>{
             {lo, true}, {hi, true}, {lo - 1e-6, false}, {hi + 1e-6, false}}) {
      Eigen::VectorXd p = q;
      p[j] = value;
      EXPECT_EQ(model.WithinLimits(p), inside) << "joint " << j + 1 << " at " << value;
    }
  }
  q[3] = 100;  // continuous
  EXPECT_TRUE(model.WithinLimits(q));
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
  // With the package beside the URDF too (urdf.h's ancestors rule), the search path still wins;
  // and of two search roots holding it, the first.
  WriteFile(dir / "pkg/cube.stl", CubeStl());
  EXPECT_TRUE(fs::equivalent(ParseUrdfString(xml, "s.urdf", dir).links[0].visuals[0].mesh_path,
                             dir / "pkg/cube.stl"));
  EXPECT_TRUE(
      fs::equivalent(ParseUrdfString(xml, "s.urdf", dir, options).links[0].visuals[0].mesh_path,
                     dir / "elsewhere/pkg/cube.stl"));
  WriteFile(dir / "second/pkg/cube.stl", CubeStl());
  options.package_search_path = {dir / "second", dir / "elsewhere"};
  EXPECT_TRUE(
      fs::equivalent(ParseUrdfString(xml, "s.urdf", dir, options).links[0].visuals[0].mesh_path,
                     dir / "second/pkg/cube.stl"));
}

}  // namespace
}  // namespace cylpose::robots
