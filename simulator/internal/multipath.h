#pragma once
// Multipath interference (NoiseOptions::multipath, simulator/sensor.h): one diffuse bounce of
// the illuminator's light from every lit surface the camera sees onto every return of a robot
// or occluder. Internal to simulator/; simulator/view_renderer.cpp calls it between the pixel
// passes and the flying pixels.
//
// The model, for a receiver pixel i at p (range r_i, unit normal n_i, incidence cos theta_i) and
// a lit patch j at q (albedo rho_j, normal n_j, solid angle dw_j of its pixel, range r_j): the
// illuminator, at the camera, gives every pixel's patch the same power I0 dw_j whatever its
// distance and tilt (the patch's area grows as r_j^2 / cos theta_j, its irradiance falls as
// cos theta_j / r_j^2); the patch re-emits rho_j of it as a Lambertian source, so p receives
// rho_j I0 dw_j (n_j . u)(-n_i . u) / (pi d^2), u = (p - q) / d, against the direct
// I0 cos theta_i / r_i^2. Their ratio w_ij, summed over j, is the indirect light's weight m_i;
// its path is longer by e_ij = r_j + d - r_i. In the small-phase limit the measured range is
// the weighted mean of the paths: r_i + sum_j w_ij e_ij / (2 (1 + m_i)).
//
// The patches are aggregated per block of kMultipathBlock x kMultipathBlock pixels (the floor,
// smooth, per block twice as wide), the floor and everything else apart (a block at a link's
// edge holds both at different depths): the
// block's albedo-weighted centroid, summed rho dw n (its emission towards u is that sum's dot
// with u, exact while the block's normals all face u) and mean range, with d^2 softened by the
// block's half footprint so that a receiver inside or beside a block meets a finite source.
// Receivers are the robot's and occluders' pixels with a return, with their own normal (one
// sample per 2 x 2 pixels stands for the cell's pixels on its object): a convex
// surface never sees its own block's centroid in front of its tangent plane, so it gets
// nothing from itself. Visibility between p and q is not tested (a concave corner's patches
// see each other; light through a third surface is counted). The floor's own returns keep
// their depths: no estimator reads them.

#include <vector>

namespace cylpose::simulator::internal {

inline constexpr int kMultipathBlock = 16;

// What the passes leave of each pixel for multipath, in the camera frame.
struct MultipathPixels {
  std::vector<int> object;        // Scene::object() index of the hit; -1: nothing
  std::vector<float> t;           // the hit's true z-depth
  std::vector<float> nx, ny, nz;  // its unit normal, facing the camera
  void Resize(int n) {
    object.resize(n);
    for (auto* v : {&t, &nx, &ny, &nz}) v->resize(n);
  }
};

// One view's pixels as multipath reads them.
struct MultipathView {
  int W{0}, H{0};
  const float* x{nullptr};  // pixel centres' normalized coordinates
  const float* y{nullptr};
  const float* ray{nullptr};          // |(x, y, 1)|
  const float* solid_angle{nullptr};  // of each pixel, sr
  const MultipathPixels* pixels{nullptr};
  const float* albedo{nullptr};  // infrared albedo by object + 1
  int floor_object{-1};
  float focal_px{1};  // mean of fx and fy
};

// The blocks' sources (structure of arrays; blocks without a hit left out, padded with sources
// that emit nothing to a multiple of kMultipathLanes).
inline constexpr int kMultipathLanes = 8;
struct MultipathSources {
  std::vector<float> qx, qy, qz;  // albedo-weighted centroid
  std::vector<float> wx, wy, wz;  // sum of albedo x pixel solid angle x normal
  std::vector<float> range;       // albedo-weighted mean range
  std::vector<float> soft2;       // softening of d^2: the block's half footprint, squared
  // For bounds on many pairs at once: |W|, |W|_1, |q|_1.
  std::vector<float> w_norm, w_abs, q_abs;
  void Build(const MultipathView& v);
  int size() const { return static_cast<int>(qx.size()); }
};

// The bias is evaluated at one sample pixel per 2 x 2 cell (even row and column), for the
// samples that are receivers (robot or occluder returns) eight at a time: Collect lists them,
// ComputeMultipathSamples gives groups of eight their biases.
struct MultipathReceivers {
  std::vector<int> pixel;  // ordered by the normal's direction; padded to groups of eight
  // The view's receiver samples from depth_m (z-depth, 0 for no return) before any bias moves
  // it; every sample's sample_bias NaN until ComputeMultipathSamples gives a receiver its own.
  void Collect(const MultipathView& v, const float* depth_m, float* sample_bias);
  int groups() const { return static_cast<int>(pixel.size()) / kMultipathLanes; }

 private:
  std::vector<int> found_, start_;
};
// Groups [g0, g1)'s biases (the indirect light scaled by `scale`) into sample_bias.
void ComputeMultipathSamples(const MultipathView& v, const MultipathSources& sources, float scale,
                             const MultipathReceivers& receivers, int g0, int g1,
                             float* sample_bias);
// Then rows [v0, v1): each robot or occluder return's range moved by its cell's sample's bias
// (its own where the sample is elsewhere), with the indirect light scaled by `scale`.
void AddMultipathBias(const MultipathView& v, const MultipathSources& sources, float scale, int v0,
                      int v1, const float* sample_bias, float* depth_m);

}  // namespace cylpose::simulator::internal
