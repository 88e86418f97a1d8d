#pragma once
// The view renderer's scratch buffers (simulator/view_renderer.cpp), owned by a ViewWorkspace.
// Internal to simulator/.

#include <algorithm>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "core/camera.h"
#include "simulator/internal/link_visibility.h"
#include "simulator/internal/paint_field.h"
#include "simulator/scene.h"

namespace cylpose::simulator::internal {

// The pixel-centre table of one intrinsics, kept in the view's workspace: undistorted
// normalized coordinates.
struct CentreTable {
  CameraIntrinsics intrinsics;
  std::vector<float> x, y;
  Eigen::AlignedBox2f extent;  // theirs, widened by a margin for jittered rays
  // Per pixel: the length of its ray (x, y, 1) and its solid angle, 1 / (fx fy) on the axis,
  // shrinking as cos^3 of the angle off it (multipath's source weights).
  std::vector<float> ray, solid_angle;
};

// A shaded pixel's inputs and terms of the lab's shading (LabShade), each a plane of the chunk's
// shaded pixels in order: normal, ray, albedo (r, g, b), colour draws (r, g, b), Lambert factor,
// n . h, highlight.
enum LabPlane {
  kLabNx,
  kLabNy,
  kLabNz,
  kLabDx,
  kLabDy,
  kLabDz,
  kLabAr,
  kLabAg,
  kLabAb,
  kLabGr,
  kLabGg,
  kLabGb,
  kLabLambert,
  kLabNh,
  kLabHighlight,
  kLabPlanes
};

// Rows are rendered a chunk at a time, every per-pixel quantity of the chunk in its own array
// (structure of arrays): the loops over them vectorize and the chunk stays in cache between
// passes. Reused across chunks and views (one per thread of a ViewWorkspace): allocating (and
// page-faulting) a few megabytes per view cost more than the ray casting.
constexpr int kChunkRows = 4;
struct Chunk {
  std::vector<std::uint32_t> lo, hi, bits;  // each pixel's key halves; one draw's bits
  std::vector<std::uint8_t> r8, g8, b8;     // colour
  std::vector<float> nu, nv;                // lateral normal draws
  std::vector<float> x, y;                  // the ray's normalized camera coordinates
  std::vector<float> dx, dy, dz;            // and its direction in B
  std::vector<float> ax, ay, az;            // the directions of the whole chunk
  std::vector<int> object;                  // hit: Scene::object() index, -1 nothing
  std::vector<float> t, nx, ny, nz;         // hit: Embree's t (the z-depth) and unit normal
  std::vector<float> cos_theta;             // of the incidence
  std::vector<float> sigma;                 // the lateral sigma each ray was cast with, px
  std::vector<int> floor_object;            // a second pass's floor hits
  std::vector<float> floor_t, floor_nz;
  std::vector<float> g_axial, g_amplitude, g_r, g_g, g_b;  // normal draws
  std::vector<int> cast, recast;                           // pixels queued for casting
  std::vector<int> cell;                                   // of the frustum grid
  std::vector<std::uint8_t> grazing;
  std::vector<Eigen::Vector3f> cast_dirs;  // the robot's rays, their limits and hits
  std::vector<float> cast_tfar;
  std::vector<RayHit> cast_hits;
  std::vector<std::uint32_t> cast_bits;  // the objects each cast ray may meet (FrustumGrid)
  std::vector<int> shape_ray;            // one occluder's rays: their pixels, directions, hits
  std::vector<float> shape_dx, shape_dy, shape_dz, shape_t, shape_nx, shape_ny, shape_nz;
  std::vector<std::uint8_t> shape_hit;
  // The lab's shading (ColourOptions), by shaded pixel: its pixel, whether it is lit, its
  // paint field, the field's terms, its planes (LabPlane), its colour; the shadow rays' shaded
  // pixels, origins and results.
  std::vector<int> shaded_pixel;
  std::vector<std::uint8_t> lit, lab_rgb;
  std::vector<float> paint, paint_terms, lab;
  std::vector<Eigen::Vector3f> shadow_from;
  std::vector<std::uint8_t> blocked;
  std::vector<int> shadow_of;
  PaintField paint_field{0};  // its cells kept from chunk to chunk
  AloneScratch alone;

  void Resize(int n) {
    for (auto* v : {&lo, &hi, &bits}) v->resize(n);
    for (auto* v : {&r8, &g8, &b8}) v->resize(n);
    for (auto* v :
         {&nu, &nv,        &x,     &y,       &dx,       &dy,      &dz,          &t,   &nx,  &ny,
          &nz, &cos_theta, &sigma, &floor_t, &floor_nz, &g_axial, &g_amplitude, &g_r, &g_g, &g_b}) {
      v->resize(n);
    }
    for (auto* v : {&ax, &ay, &az}) v->resize(n);
    for (auto* v : {&object, &floor_object, &cast, &recast, &cell}) v->resize(n);
    grazing.resize(n);
    cast_dirs.resize(n);
    cast_tfar.resize(n);
    cast_hits.resize(n);
    cast_bits.resize(n);
    shape_ray.resize(n);
    for (auto* v : {&shape_dx, &shape_dy, &shape_dz, &shape_t, &shape_nx, &shape_ny, &shape_nz}) {
      v->resize(n);
    }
    shape_hit.resize(n);
    shaded_pixel.resize(n);
    for (auto* v : {&lit, &blocked}) v->resize(n);
    lab_rgb.resize(3 * static_cast<size_t>(n));
    paint.resize(n);
    // LabShade's planes are up to n + 31 floats apart (an odd number of cache lines).
    paint_terms.resize(static_cast<size_t>(n + 31) * kPaintTerms);
    lab.resize(static_cast<size_t>(n + 31) * kLabPlanes);
    shadow_from.resize(n);
    shadow_of.resize(n);
  }
};

// One row's buffers for the flying pixels and the quantisation (FinishRow).
struct RowScratch {
  std::vector<float> padded, other, zeros;
  std::vector<float> px, py, pz;
  std::vector<double> z;
  std::vector<std::uint8_t> candidate, valid;
  std::vector<int> bin;  // colour registration's

  void Resize(int w) {
    padded.assign(w + 2, 0.0f);
    zeros.assign(w, 0.0f);
    other.resize(w);
    for (auto* b : {&px, &py, &pz}) b->resize(w);
    candidate.resize(w);
    valid.resize(w);
    z.resize(w);
    bin.resize(w);
  }
};

}  // namespace cylpose::simulator::internal
