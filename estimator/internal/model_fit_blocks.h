#pragma once
// model_fit's passes over the paired points, four points at a time: the pairing gathered into
// blocks of one visual and one camera, by coordinate; the gate's pass, which gives each point its
// distance, noise sigma and Jacobian row where the gate's pairing was made; and the
// Levenberg-Marquardt evaluation's pass, which sums what an evaluation needs of a block (the
// cost, and the normal equations' s^2 u u^T and f s u; see model_fit_problem.cpp); and Pair's
// pass over one primitive candidate. A block shares its surface, its transform and its group of
// the normal equations, so the pass has no branch per point: the closed forms are written with
// selects, and the loop runs on four lanes (compiled for AVX2 and for the baseline, as the wall
// fit's passes; the file is built without FMA contraction, so both give the same bits).
// Internal to estimator/.

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace cylpose::estimator::model_fit {

struct PairSample;  // model_fit_geometry.h: a point's sample of a surface

// The paired points of a fit's gate in blocks. Each block's points are contiguous and padded to
// a multiple of four with copies of its last point whose inverse sigma is 0 (they add nothing).
struct Blocks {
  static constexpr size_t kLanes = 4;
  struct Block {
    int visual{0};
    int camera{-1};           // the correction that moves its points; -1: none
    size_t begin{0}, end{0};  // padded
    int count{0};             // its pairs, without the padding
  };
  std::vector<Block> blocks;
  // Per point: where it is and the eye that saw it, in B; on a mesh visual its linearisation
  // (the pairing's sample: point and normal in G, distance); its index in the pairing.
  std::vector<double> px, py, pz, ex, ey, ez;
  std::vector<double> p0x, p0y, p0z, n0x, n0y, n0z, d0;
  std::vector<int> index;
  // GatePass's, per point: the distance, its noise sigma and the inverse (0 in the padding),
  // and the Jacobian's rows by joint (J[j][slot]).
  std::vector<double> d, sigma, inv_sigma;
  std::array<std::vector<double>, 6> J;
  // GatherBlocks' counting sort: each pair's key (visual and camera), and per key its count,
  // its next slot and its last pair.
  std::vector<int> key, count, next, last;
};

enum class BlockSurface { kCylinder, kBox, kSphere, kLinearised };

// A mesh's distance field as NearestPass samples it (robots::DistanceField::Layout), and the
// mesh's bounding box in G.
struct BlockField {
  double origin[3]{}, h{1}, inv_h{1};
  int size[3]{}, bricks[3]{};
  const std::int16_t* values{nullptr};
  double box_centre[3]{}, box_half[3]{};
};

// A block's surface in the closed form of robots::SignedDistance (or the linearisation, for a
// mesh) and its visual's pose X_GB (p_G = Rg p + tg, row-major). A mesh's field, for
// NearestPass.
struct BlockSurfaceInput {
  BlockSurface surface{BlockSurface::kCylinder};
  double Rg[9]{}, tg[3]{};
  double half[3]{};  // box: half edges; cylinder: half[2] its half length
  double radius{0};  // cylinder, sphere
  BlockField field;  // mesh (kLinearised)
};

// What a pass over one block needs beside its surface: the camera's increment, when its points
// are corrected (moved = Rc (p - e) + e + tc, row-major; else moved = p), and Huber's k.
struct BlockPassInput {
  const Blocks* blocks{nullptr};
  size_t begin{0}, end{0};
  BlockSurfaceInput at;
  bool corrected{false};
  double Rc[9]{}, tc[3]{};
  double huber{1};  // in sigmas
};

// What the gate's pass over one block needs beside its surface: the joints' axes and moments
// in B (Pluecker coordinates; the Jacobian's row j is -axis_j . (p x n) - n . moment_j for the
// joints that move the visual, else 0) and the noise model (FitGeometry::NormalSigma).
struct GatePassInput {
  Blocks* blocks{nullptr};
  size_t begin{0}, end{0};
  BlockSurfaceInput at;
  double axis[6][3]{}, moment[6][3]{};
  bool moved_by[6]{};
  double axial_mm[3]{}, lateral_rad{0};
};

// A block's sums: the upper triangle of sum s^2 u u^T in the order (b = 0..5, a = 0..b), the
// gradient's sum f s u, and sum f^2, with u = (moved x n_B, n_B), f the Huber residual of
// d / sigma and s its slope over sigma.
struct BlockSums {
  double S[21]{}, v[6]{}, cost{0};
};

void BlockPass(const BlockPassInput& in, BlockSums* out);
// The gate's pass: each point's distance, noise sigma (and its inverse) and Jacobian row into
// the blocks' per-point outputs, at the posture the surface input holds.
void GatePass(const GatePassInput& in);
// Pair's pass over a candidate: for the points [begin, end) of px, py, pz (in B, a multiple of
// four), |their distance| to the surface `at`; where it is below best[k], best[k] takes it and
// visual[k] becomes `id` (visual may be null: best alone) and, for a mesh, sample[k] the sample
// (may be null). In candidate order, a tie keeps the earlier, as Nearest does. A mesh is its
// field's trilinear sample, as robots::DistanceField::Sample gives it (the same bits), taken only
// where the mesh's box is nearer than best[k], as FitGeometry::Nearer takes it.
void NearestPass(const BlockSurfaceInput& at, const double* px, const double* py, const double* pz,
                 size_t begin, size_t end, int id, double* best, int* visual,
                 PairSample* sample = nullptr);
// The same passes built for the baseline alone, for the test that the two builds agree.
void BlockPassBaseline(const BlockPassInput& in, BlockSums* out);
void GatePassBaseline(const GatePassInput& in);

}  // namespace cylpose::estimator::model_fit
