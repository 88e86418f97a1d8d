#include <cmath>
#include <memory>
#include <random>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "estimator/internal/camera_fit.h"
#include "estimator/internal/model_fit_blocks.h"
#include "estimator/internal/model_fit_geometry.h"
#include "robots/mesh.h"
#include "robots/signed_distance.h"
#include "tests/support/model_fit_frames.h"

namespace cylpose::estimator::model_fit {
namespace {

using Surface = BlockSurface;

// One block of points around a surface, and the pass's input for it.
struct Case {
  robots::SurfaceShape shape;
  Eigen::Isometry3d X_GB{Eigen::Isometry3d::Identity()};
  bool corrected{false};
  Eigen::Matrix3d Rc{Eigen::Matrix3d::Identity()};
  Eigen::Vector3d tc{Eigen::Vector3d::Zero()};
  std::vector<Eigen::Vector3d> p_B, eye_B, p0_G, n0_G;
  std::vector<double> sigma, d0;
  double huber{2};
  Blocks blocks;

  BlockPassInput Input() {
    const size_t n = p_B.size();
    const size_t padded = (n + Blocks::kLanes - 1) / Blocks::kLanes * Blocks::kLanes;
    for (std::vector<double>* v :
         {&blocks.px, &blocks.py, &blocks.pz, &blocks.ex, &blocks.ey, &blocks.ez, &blocks.inv_sigma,
          &blocks.p0x, &blocks.p0y, &blocks.p0z, &blocks.n0x, &blocks.n0y, &blocks.n0z, &blocks.d0,
          &blocks.d, &blocks.sigma}) {
      v->assign(padded, 0);
    }
    for (std::vector<double>& row : blocks.J) row.assign(padded, 0);
    for (size_t slot = 0; slot < padded; ++slot) {
      const size_t i = std::min(slot, n - 1);  // the padding: the last point, weight 0
      blocks.px[slot] = p_B[i].x();
      blocks.py[slot] = p_B[i].y();
      blocks.pz[slot] = p_B[i].z();
      blocks.ex[slot] = eye_B[i].x();
      blocks.ey[slot] = eye_B[i].y();
      blocks.ez[slot] = eye_B[i].z();
      blocks.inv_sigma[slot] = slot < n ? 1 / sigma[i] : 0.0;
      blocks.p0x[slot] = p0_G[i].x();
      blocks.p0y[slot] = p0_G[i].y();
      blocks.p0z[slot] = p0_G[i].z();
      blocks.n0x[slot] = n0_G[i].x();
      blocks.n0y[slot] = n0_G[i].y();
      blocks.n0z[slot] = n0_G[i].z();
      blocks.d0[slot] = d0[i];
    }
    BlockPassInput in;
    in.blocks = &blocks;
    in.begin = 0;
    in.end = padded;
    in.at = At();
    in.corrected = corrected;
    for (int a = 0; a < 3; ++a) {
      for (int c = 0; c < 3; ++c) in.Rc[3 * a + c] = Rc(a, c);
      in.tc[a] = tc[a];
    }
    in.huber = huber;
    return in;
  }

  BlockSurfaceInput At() const { return SurfaceInput(shape, X_GB); }

  // The distance and normal (in G) at p_G by the library's closed form, or the linearisation.
  double Distance(size_t i, const Eigen::Vector3d& p_G, Eigen::Vector3d* n_G) const {
    if (shape.type == robots::ShapeType::kMesh) {
      *n_G = n0_G[i];
      return d0[i] + n_G->dot(p_G - p0_G[i]);
    }
    return robots::SignedDistance(shape, p_G, n_G);
  }

  // The sums point by point through the library's own closed forms and Huber residual: the
  // form the fit's evaluation had before the blocks.
  BlockSums Reference() const {
    BlockSums out;
    for (size_t i = 0; i < p_B.size(); ++i) {
      const Eigen::Vector3d moved =
          corrected ? Eigen::Vector3d(Rc * (p_B[i] - eye_B[i]) + eye_B[i] + tc) : p_B[i];
      Eigen::Vector3d n_G;
      const double d = Distance(i, X_GB * moved, &n_G);
      const Eigen::Vector3d n_B = X_GB.linear().transpose() * n_G;
      double slope = 0;
      const double f = HuberResidual(d / sigma[i], huber, &slope);
      const double s = slope / sigma[i];
      const Eigen::Vector3d pn = s * moved.cross(n_B), sn = s * n_B;
      const double u[6] = {pn.x(), pn.y(), pn.z(), sn.x(), sn.y(), sn.z()};
      out.cost += f * f;
      int k = 0;
      for (int b = 0; b < 6; ++b) {
        out.v[b] += f * u[b];
        for (int a = 0; a <= b; ++a) out.S[k++] += u[a] * u[b];
      }
    }
    return out;
  }
};

// Points around the surface (within 1.5 times its extent, so every branch of its closed form
// is taken: beyond a rim, at a side, at a cap, inside), through a random pose and camera
// correction, with sigmas that put the residuals on both sides of Huber's k.
Case MakeCase(Surface surface, bool corrected, bool identity, unsigned seed, size_t n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1, 1), positive(0.01, 0.05);
  Case c;
  c.corrected = corrected;
  switch (surface) {
    case Surface::kCylinder:
      c.shape.type = robots::ShapeType::kCylinder;
      c.shape.radius_m = 0.06;
      c.shape.half = Eigen::Vector3d(0.06, 0.06, 0.2);
      break;
    case Surface::kBox:
      c.shape.type = robots::ShapeType::kBox;
      c.shape.half = Eigen::Vector3d(0.1, 0.05, 0.15);
      break;
    case Surface::kSphere:
      c.shape.type = robots::ShapeType::kSphere;
      c.shape.radius_m = 0.08;
      c.shape.half = Eigen::Vector3d::Constant(0.08);
      break;
    case Surface::kLinearised:
      c.shape.type = robots::ShapeType::kMesh;
      c.shape.half = Eigen::Vector3d(0.1, 0.1, 0.1);
      break;
  }
  if (!identity) {
    c.X_GB.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, -2, 0.5).normalized()).matrix();
    c.X_GB.translation() = Eigen::Vector3d(0.3, -0.2, 0.5);
    c.Rc = RotationFromVector(Eigen::Vector3d(0.01, -0.02, 0.015));
    c.tc = Eigen::Vector3d(0.004, -0.003, 0.01);
  }
  const Eigen::Vector3d eye(1.5, 0.8, 1.2);  // the eye at range 1-2 m: both noise terms count
  for (size_t i = 0; i < n; ++i) {
    Eigen::Vector3d p_G(unit(rng), unit(rng), unit(rng));
    p_G = 1.5 * p_G.cwiseProduct(c.shape.half);
    if (i == 0) p_G.setZero();  // the centre: a cylinder's axis, a sphere's centre
    if (i == 1) p_G = Eigen::Vector3d(0, 0, 0.3);  // on a cylinder's axis beyond its cap
    const Eigen::Vector3d moved = c.X_GB.inverse() * p_G;
    c.eye_B.push_back(eye);
    c.p_B.push_back(corrected ? Eigen::Vector3d(c.Rc.transpose() * (moved - eye - c.tc) + eye)
                              : moved);
    c.sigma.push_back(positive(rng));
    c.p0_G.push_back(Eigen::Vector3d(unit(rng), unit(rng), unit(rng)) * 0.1);
    c.n0_G.push_back(Eigen::Vector3d(unit(rng), unit(rng), unit(rng)).normalized());
    c.d0.push_back(0.02 * unit(rng));
  }
  return c;
}

// Joint axes and moments for the gate's pass: arbitrary lines (the pass only combines them).
Eigen::Vector3d Axis(int j) { return Eigen::Vector3d(1, 0.5 * j, -0.3 + 0.2 * j).normalized(); }
Eigen::Vector3d Moment(int j) { return Eigen::Vector3d(0.1 * j, -0.2, 0.05).cross(Axis(j)); }

GatePassInput GateInput(Case& c) {
  const FitGeometry& g = cylpose::testing::Ur5Geometry();
  GatePassInput in;
  in.blocks = &c.blocks;
  in.begin = 0;
  in.end = c.blocks.px.size();
  in.at = c.At();
  for (int j = 0; j < 6; ++j) {
    for (int a = 0; a < 3; ++a) {
      in.axis[j][a] = Axis(j)[a];
      in.moment[j][a] = Moment(j)[a];
    }
    in.moved_by[j] = j != 2;  // one joint that does not move it
  }
  for (int a = 0; a < 3; ++a) in.axial_mm[a] = g.options().axial_sigma_mm[a];
  in.lateral_rad = g.options().lateral_sigma_rad;
  return in;
}

// The pass sums what the point-by-point evaluation summed: the same products, added in another
// order (four lanes, then the lanes), and a division replaced by a product with the inverse
// sigma, so the sums agree to rounding: 1e-12 of the largest term's scale, for sums of 13 to 41
// terms of magnitude at most about 1e3 (z <= 1.5 x 0.2 / 0.01 = 30, s <= 100).
TEST(BlockPass, SumsWhatThePointByPointEvaluationSums) {
  for (Surface surface :
       {Surface::kCylinder, Surface::kBox, Surface::kSphere, Surface::kLinearised}) {
    for (bool corrected : {false, true}) {
      for (bool identity : {true, false}) {
        for (size_t n : {size_t{13}, size_t{41}}) {
          Case c = MakeCase(surface, corrected, identity, 7 + static_cast<unsigned>(n), n);
          const BlockPassInput in = c.Input();
          BlockSums got;
          BlockPass(in, &got);
          const BlockSums want = c.Reference();
          const auto near = [](double a, double b) {
            return std::abs(a - b) <= 1e-12 * std::max({1.0, std::abs(a), std::abs(b)});
          };
          const std::string where = "surface " + std::to_string(static_cast<int>(surface)) +
                                    (corrected ? " corrected" : "") +
                                    (identity ? " identity" : "") + " n " + std::to_string(n);
          EXPECT_TRUE(near(got.cost, want.cost)) << where << ": " << got.cost << " " << want.cost;
          for (int k = 0; k < 21; ++k) {
            EXPECT_TRUE(near(got.S[k], want.S[k]))
                << where << " S[" << k << "] " << got.S[k] << " " << want.S[k];
          }
          for (int k = 0; k < 6; ++k) {
            EXPECT_TRUE(near(got.v[k], want.v[k]))
                << where << " v[" << k << "] " << got.v[k] << " " << want.v[k];
          }
          EXPECT_GT(want.cost, 0) << where;  // the case is not empty
        }
      }
    }
  }
}

// The AVX2 clone and the baseline build add the same products in the same order, without FMA:
// the same bits.
TEST(BlockPass, TheVectorBuildAgreesWithTheBaselineBitForBit) {
  for (Surface surface :
       {Surface::kCylinder, Surface::kBox, Surface::kSphere, Surface::kLinearised}) {
    Case c = MakeCase(surface, true, false, 99, 37);
    const BlockPassInput in = c.Input();
    BlockSums vector_build, baseline;
    BlockPass(in, &vector_build);
    BlockPassBaseline(in, &baseline);
    EXPECT_EQ(vector_build.cost, baseline.cost);
    for (int k = 0; k < 21; ++k) EXPECT_EQ(vector_build.S[k], baseline.S[k]) << k;
    for (int k = 0; k < 6; ++k) EXPECT_EQ(vector_build.v[k], baseline.v[k]) << k;
    GatePassInput gate = GateInput(c);
    GatePass(gate);
    const Blocks vector_gate = c.blocks;
    GatePassBaseline(gate);
    EXPECT_EQ(vector_gate.d, c.blocks.d);
    EXPECT_EQ(vector_gate.sigma, c.blocks.sigma);
    EXPECT_EQ(vector_gate.inv_sigma, c.blocks.inv_sigma);
    EXPECT_EQ(vector_gate.J, c.blocks.J);
  }
}

// The gate's pass gives each point what Distances with the Jacobian and Sigmas gave it: the
// library's closed form, the noise model's sigma (FitGeometry::NormalSigma) and the row
// -axis . (p x n) - n . moment of each joint that moves the visual (0 for the others), to
// rounding (1e-12 relative: the same operations, some in another order).
TEST(GatePass, GivesEachPointItsDistanceSigmaAndJacobianRow) {
  const FitGeometry& g = cylpose::testing::Ur5Geometry();
  for (Surface surface :
       {Surface::kCylinder, Surface::kBox, Surface::kSphere, Surface::kLinearised}) {
    for (bool identity : {true, false}) {
      Case c = MakeCase(surface, false, identity, 3, 23);
      c.Input();  // lays the points out
      const GatePassInput in = GateInput(c);
      GatePass(in);
      for (size_t i = 0; i < c.p_B.size(); ++i) {
        Eigen::Vector3d n_G;
        const double d = c.Distance(i, c.X_GB * c.p_B[i], &n_G);
        const Eigen::Vector3d n_B = c.X_GB.linear().transpose() * n_G;
        const double sigma = g.NormalSigma(c.p_B[i], c.eye_B[i], n_B);
        const auto near = [](double a, double b) {
          return std::abs(a - b) <= 1e-12 * std::max(1.0, std::abs(b));
        };
        EXPECT_TRUE(near(c.blocks.d[i], d)) << i << ": " << c.blocks.d[i] << " " << d;
        EXPECT_TRUE(near(c.blocks.sigma[i], sigma)) << i;
        EXPECT_TRUE(near(c.blocks.inv_sigma[i], 1 / sigma)) << i;
        const Eigen::Vector3d m = c.p_B[i].cross(n_B);
        for (int j = 0; j < 6; ++j) {
          const double want = in.moved_by[j] ? -Axis(j).dot(m) - n_B.dot(Moment(j)) : 0.0;
          EXPECT_TRUE(near(c.blocks.J[j][i], want)) << i << " joint " << j;
        }
      }
    }
  }
}

}  // namespace
}  // namespace cylpose::estimator::model_fit

namespace cylpose::estimator::model_fit {
namespace {

// On a frame's pairing: the gate's residuals are Distances' with the Jacobian and Sigmas', in
// the pairing's order, to rounding (1e-12 relative, as above); the blocks hold every pair once,
// each block one visual and one camera, and the padding weighs nothing.
TEST(GateResiduals, AreWhatDistancesAndSigmasGiveThePairing) {
  const FitGeometry& g = cylpose::testing::Ur5Geometry();
  const Eigen::VectorXd q = cylpose::testing::ModelFitPosture();
  Workspace w;
  g.Collect(cylpose::testing::NoiseFreeFrame(q), &w);
  g.Pair(w.points, q, g.options().gates_m.back(), 1, &w);
  const size_t n = w.p_B.size();
  ASSERT_GT(n, 1000u);
  const int cameras = static_cast<int>(w.cameras.size());
  ASSERT_GE(cameras, 1);
  g.GateResiduals(q, cameras, &w);
  Residuals want;
  g.Distances(w.p_B, w.visual, q, Derivatives::kJacobian, &want);
  g.Sigmas(w, &want);
  const auto near = [](double a, double b) {
    return std::abs(a - b) <= 1e-12 * std::max(1.0, std::abs(b));
  };
  ASSERT_EQ(w.r.d.size(), n);
  ASSERT_EQ(w.r.J.size(), 6 * n);
  for (size_t i = 0; i < n; ++i) {
    ASSERT_TRUE(near(w.r.d[i], want.d[i])) << i;
    ASSERT_TRUE(near(w.r.sigma[i], want.sigma[i])) << i;
    for (int j = 0; j < 6; ++j) ASSERT_TRUE(near(w.r.J[6 * i + j], want.J[6 * i + j])) << i;
  }
  std::vector<int> seen(n, 0);
  for (const Blocks::Block& block : w.blocks.blocks) {
    EXPECT_EQ((block.end - block.begin) % Blocks::kLanes, 0u);
    EXPECT_LT(block.end - block.begin, block.count + Blocks::kLanes);
    for (size_t slot = block.begin; slot < block.end; ++slot) {
      const int i = w.blocks.index[slot];
      EXPECT_EQ(w.visual[i], block.visual);
      EXPECT_EQ(w.camera[i] < cameras ? w.camera[i] : -1, block.camera);
      if (slot < block.begin + block.count) {
        ++seen[i];
        EXPECT_TRUE(near(w.blocks.inv_sigma[slot], 1 / want.sigma[i]));
      } else {
        EXPECT_EQ(w.blocks.inv_sigma[slot], 0.0);
      }
    }
  }
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), static_cast<long>(n));
}

// A mesh's pass samples its field as robots::DistanceField::Sample does, where FitGeometry::Nearer
// would: the same operations in the same order, in a file built without FMA contraction, so
// every best distance, visual and sample is the same bits (EXPECT_EQ). The points reach past the
// grid (its off-grid branch), and the bests before the pass are drawn so that some boxes are
// nearer than the best and some are not (both branches of the box test).
TEST(NearestPass, SamplesAMeshsFieldWhereItsBoxIsNearerAsNearerDoes) {
  const Eigen::Vector3f h(0.1f, 0.05f, 0.15f);
  const robots::TriangleMesh mesh = robots::BoxTriangles(h);
  robots::SurfaceShape shape;
  shape.type = robots::ShapeType::kMesh;
  shape.field = std::make_shared<const robots::DistanceField>(mesh);
  const Eigen::Vector3d box_centre = Eigen::Vector3d::Zero(), box_half = h.cast<double>();
  Eigen::Isometry3d X_GB = Eigen::Isometry3d::Identity();
  X_GB.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  X_GB.translation() = Eigen::Vector3d(0.01, -0.02, 0.03);
  BlockSurfaceInput at = SurfaceInput(shape, X_GB);
  for (int a = 0; a < 3; ++a) {
    at.field.box_centre[a] = box_centre[a];
    at.field.box_half[a] = box_half[a];
  }
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> coordinate(-0.4, 0.4), bound(0.0, 0.25);
  const size_t n = 4000;
  std::vector<double> px(n), py(n), pz(n), best(n);
  for (size_t i = 0; i < n; ++i) {
    px[i] = coordinate(rng), py[i] = coordinate(rng), pz[i] = coordinate(rng);
    best[i] = bound(rng);
  }
  std::vector<double> want_best = best;
  std::vector<int> want_visual(n, -1), visual(n, -1);
  std::vector<PairSample> want_sample(n), sample(n);
  int sampled = 0, skipped = 0, off_grid = 0;
  for (size_t i = 0; i < n; ++i) {  // Nearer, point by point
    const Eigen::Vector3d p_G = X_GB * Eigen::Vector3d(px[i], py[i], pz[i]);
    const double box = ((p_G - box_centre).cwiseAbs() - box_half).cwiseMax(0.0).squaredNorm();
    if (box >= want_best[i] * want_best[i]) {
      ++skipped;
      continue;
    }
    Eigen::Vector3d n_G;
    const double d = shape.field->Sample(p_G, &n_G);
    const Eigen::Vector3d u = (p_G - shape.field->layout().origin) / shape.field->resolution_m();
    off_grid += (u.array() < 0).any() ||
                (u.array() > (shape.field->size().array() - 1).cast<double>()).any();
    ++sampled;
    if (!(std::abs(d) < want_best[i])) continue;
    want_best[i] = std::abs(d);
    want_visual[i] = 5;
    want_sample[i] = {p_G, n_G, d};
  }
  NearestPass(at, px.data(), py.data(), pz.data(), 0, n, 5, best.data(), visual.data(),
              sample.data());
  for (size_t i = 0; i < n; ++i) {
    ASSERT_EQ(best[i], want_best[i]) << i;
    ASSERT_EQ(visual[i], want_visual[i]) << i;
    if (want_visual[i] < 0) continue;
    for (int a = 0; a < 3; ++a) {
      ASSERT_EQ(sample[i].p_G[a], want_sample[i].p_G[a]) << i;
      ASSERT_EQ(sample[i].n_G[a], want_sample[i].n_G[a]) << i;
    }
    ASSERT_EQ(sample[i].d, want_sample[i].d) << i;
  }
  // Both branches of the box test and the grid's outside were exercised.
  EXPECT_GT(sampled, 500);
  EXPECT_GT(skipped, 500);
  EXPECT_GT(off_grid, 100);
}

}  // namespace
}  // namespace cylpose::estimator::model_fit
