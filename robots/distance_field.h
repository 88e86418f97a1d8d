#pragma once
// A triangle mesh's signed distance as a grid sampled once at load and interpolated trilinearly:
// what model_fit pairs points with when a visual is a mesh. Queries cost what a primitive's closed
// form costs (eight reads), whatever the mesh's size; the exact distance to the triangles
// (ExactMeshDistance, a brute-force scan) is the oracle the tests hold the grid to.
//
// Built as Batty's SDFGen builds one (the exact distance to the nearest triangle in a band of one
// cell around each triangle, then that triangle handed on to the neighbours by fast sweeping,
// each node's distance exact to the triangle it ends with), with the sign by crossing parity
// along grid lines, voted over the three axes so that a hole or a duplicated face on one line
// does not turn a node inside out. Overlapping closed shells in one mesh make the overlap read as
// outside; each closed part is best a visual (or a mesh) of its own.

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "robots/robot_description.h"

namespace cylpose::robots {

struct DistanceFieldOptions {
  // Grid spacing. Trilinear interpolation of a distance whose level sets curve with radius R is
  // off by about h^2 / (8 R): 0.02 mm at 2.5 mm for a 40 mm tube; more at sharp edges, within
  // a cell of them.
  double resolution_m{0.0025};
  // The grid extends this far beyond the mesh's bounds; farther points get the distance to the
  // grid's box added to the value at its boundary (an upper bound of the true distance).
  double padding_m{0.05};
  // At most this many grid nodes (memory: about 4 bytes each): a coarser spacing is chosen above
  // it.
  std::int64_t max_nodes{16'000'000};
};

// Memory for a field's values: blocks of 2 MB or more on 2 MB boundaries and marked for the
// kernel's transparent huge pages (madvise; where they are off this is plain memory). A
// field's samples fall on random pages of some megabytes: with 4 KB pages nearly each one also
// missed the TLB, and the prefetches waited for the page walks (68 % of Prefetch's time on the
// detailed UR5).
void* AllocateLarge(std::size_t bytes);
void FreeLarge(void* p, std::size_t bytes);
template <class T>
struct LargeAllocator {
  using value_type = T;
  LargeAllocator() = default;
  template <class U>
  LargeAllocator(const LargeAllocator<U>&) {}
  T* allocate(std::size_t n) { return static_cast<T*>(AllocateLarge(n * sizeof(T))); }
  void deallocate(T* p, std::size_t n) { FreeLarge(p, n * sizeof(T)); }
  template <class U>
  bool operator==(const LargeAllocator<U>&) const {
    return true;
  }
};

class DistanceField {
 public:
  DistanceField() = default;
  // Throws InputError(source, "mesh", ...) for a mesh with no triangles.
  DistanceField(const TriangleMesh& mesh, const DistanceFieldOptions& options = {},
                const std::string& source = "mesh");

  // Signed distance (negative inside) at p_G and its unit gradient n_G (the trilinear
  // interpolant's, normalised; the outward normal at the surface).
  double Sample(const Eigen::Vector3d& p_G, Eigen::Vector3d* n_G) const;
  // Asks the processor to fetch the memory Sample(p_G) reads: a sample of a field of some
  // megabytes waits for main memory, and a caller that knows its next points ahead can have
  // those waits overlap (model_fit's pairing: BM_Estimate/model_fit/fast/detailed 1.2x faster).
  void Prefetch(const Eigen::Vector3d& p_G) const;

  // The grid as a caller that samples several points at once reads it (model_fit's four-lane
  // passes; Sample is the reference). Per axis: u = (p_G - origin) * inv_h, c = u clamped into
  // [0, size - 1], cell = min(int(c), max(0, size - 2)), brick b = min(cell / kBrick,
  // bricks - 1), l = cell - kBrick b. The eight corners start at values +
  // ((b.z bricks.y + b.y) bricks.x + b.x) kBrickValues + (l.z kBrickNodes + l.y) kBrickNodes + l.x
  // (strides 1, kBrickNodes, kBrickNodes^2), interpolated at c - cell, in kUnit_m; off the grid
  // |(u - c) h| is added and (u - c) is the gradient. Valid while the field lives.
  struct Layout {
    Eigen::Vector3d origin;
    double h, inv_h;
    Eigen::Vector3i size, bricks;
    const std::int16_t* values;
  };
  static constexpr int kBrick = 4, kBrickNodes = kBrick + 1,
                       kBrickValues = kBrickNodes * kBrickNodes * kBrickNodes;
  Layout layout() const { return {origin_, h_, inv_h_, n_, bricks_, values_.data()}; }

  double resolution_m() const { return h_; }
  Eigen::Vector3i size() const { return n_; }  // nodes per axis
  std::size_t bytes() const { return values_.size() * sizeof(std::int16_t); }

  // Values are stored in steps of kUnit_m (5 um: a tenth of the interpolation's error at the
  // surface), saturating at +-kUnit_m 32767 = 0.16 m, four times the fit's widest gate.
  static constexpr double kUnit_m = 5e-6;

 private:
  // kBrick (public, above): bricks of 4 x 4 x 4 cells, each holding its 5 x 5 x 5 nodes (the
  // shared faces twice), so that a sample's eight corners lie in one brick of 250 bytes: a few
  // neighbouring cache lines instead of four lines a row and a slice apart.

  // The first of the eight corners of the cell holding u (p in grid units), u clamped into the
  // grid (c) and the place in the cell (f).
  // Inlined into Sample and Prefetch (as a call it delayed the read the sample waits for).
  [[gnu::always_inline]] inline const std::int16_t* Cell(const Eigen::Vector3d& u,
                                                         Eigen::Vector3d* c, double f[3]) const;

  Eigen::Vector3d origin_{Eigen::Vector3d::Zero()};
  double h_{1}, inv_h_{1};  // inv_h_ = 1 / h_: a product where a division would delay the read
  Eigen::Vector3i n_{Eigen::Vector3i::Zero()};       // nodes per axis
  Eigen::Vector3i bricks_{Eigen::Vector3i::Zero()};  // bricks per axis
  std::vector<std::int16_t, LargeAllocator<std::int16_t>> values_;
};

// The closest point of triangle (a, b, c) to p (Ericson, Real-Time Collision Detection 5.1.5).
Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c);

// The unsigned distance from p to the nearest triangle of the mesh, by scanning all of them: the
// tests' oracle.
double ExactMeshDistance(const TriangleMesh& mesh, const Eigen::Vector3d& p);

}  // namespace cylpose::robots
