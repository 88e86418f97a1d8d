#pragma once
// model_fit's Levenberg-Marquardt evaluations, four points at a time: the paired points gathered
// into blocks of one visual and one camera, by coordinate, and a pass over a block that sums what
// an evaluation needs of it (the cost, and the normal equations' s^2 u u^T and f s u; see
// model_fit_problem.cpp). A block shares its surface, its transform and its group of the normal
// equations, so the pass has no branch per point: the closed forms are written with selects, and
// the loop runs on four lanes (compiled for AVX2 and for the baseline, as the wall fit's passes;
// neither contracts to FMA, so both give the same bits). Internal to estimator/.

#include <cstddef>
#include <vector>

namespace cylpose::estimator::model_fit {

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
  // Per point: r = p - eye and eye when corrected (the correction turns about the eye), else
  // r = p and eye 0; the inverse of its noise sigma; on a mesh visual its linearisation (the
  // sample's point and normal in G and its distance), else 0.
  std::vector<double> rx, ry, rz, ex, ey, ez, inv_sigma;
  std::vector<double> p0x, p0y, p0z, n0x, n0y, n0z, d0;
  // Gather's counting sort.
  std::vector<int> key, order, start;
};

// What a pass over one block needs: its surface in the closed form of robots::SignedDistance (or
// the linearisation, for a mesh), the camera's increment and the visual's pose.
struct BlockPassInput {
  const Blocks* blocks{nullptr};
  size_t begin{0}, end{0};
  enum class Surface { kCylinder, kBox, kSphere, kLinearised } surface{Surface::kCylinder};
  bool corrected{false};
  // moved = Rc r + e + tc (row-major), when corrected; else moved = r.
  double Rc[9]{}, tc[3]{};
  // p_G = Rg moved + tg (row-major): X_GB.
  double Rg[9]{}, tg[3]{};
  double half[3]{};  // box: half edges; cylinder: half[2] its half length
  double radius{0};  // cylinder, sphere
  double huber{1};   // Huber's k, in sigmas
};

// A block's sums: the upper triangle of sum s^2 u u^T in the order (b = 0..5, a = 0..b), the
// gradient's sum f s u, and sum f^2, with u = (moved x n_B, n_B), f the Huber residual of
// d / sigma and s its slope over sigma.
struct BlockSums {
  double S[21]{}, v[6]{}, cost{0};
};

void BlockPass(const BlockPassInput& in, BlockSums* out);
// The same pass built for the baseline alone, for the test that the two builds agree.
void BlockPassBaseline(const BlockPassInput& in, BlockSums* out);

}  // namespace cylpose::estimator::model_fit
