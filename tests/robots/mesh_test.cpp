#include "robots/mesh.h"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "tests/support/temp_dir.h"

namespace cylpose::robots {
namespace {
namespace fs = std::filesystem;

// A unit right triangle and a second one, as ASCII STL.
void WriteStl(const fs::path& path) {
  std::ofstream(path) << "solid t\n"
                         " facet normal 0 0 1\n  outer loop\n"
                         "   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 1 0\n"
                         "  endloop\n endfacet\n"
                         " facet normal 0 0 1\n  outer loop\n"
                         "   vertex 1 0 0\n   vertex 1 1 0\n   vertex 0 1 0\n"
                         "  endloop\n endfacet\n"
                         "endsolid t\n";
}

TEST(LoadMesh, ReadsTrianglesAndAppliesTheScale) {
  const fs::path path = cylpose::testing::TestDir() / "square.stl";
  WriteStl(path);
  const TriangleMesh mesh = LoadMesh(path, Eigen::Vector3d(2, 3, 1));
  ASSERT_EQ(mesh.triangles.size(), 2u);
  Eigen::Vector3f lo = mesh.vertices_G_m[0], hi = lo;
  for (const Eigen::Vector3f& v : mesh.vertices_G_m) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  EXPECT_TRUE(lo.isApprox(Eigen::Vector3f(0, 0, 0)));
  EXPECT_TRUE(hi.isApprox(Eigen::Vector3f(2, 3, 0)));
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(t[k], 0);
      EXPECT_LT(t[k], static_cast<int>(mesh.vertices_G_m.size()));
    }
  }
}

TEST(LoadMesh, NamesAFileItCannotRead) {
  const fs::path dir = cylpose::testing::TestDir();
  std::ofstream(dir / "garbage.stl") << "not a mesh at all";
  for (const fs::path& p : {dir / "missing.stl", dir / "garbage.stl"}) {
    try {
      LoadMesh(p);
      ADD_FAILURE() << "loaded " << p;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), ::testing::HasSubstr(p.filename().string()));
    }
  }
}

}  // namespace
}  // namespace cylpose::robots
