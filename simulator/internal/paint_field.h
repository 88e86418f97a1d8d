#pragma once
// The paint's random field (ColourOptions::paint_variation). Internal to simulator/
// (lab_colour.cpp shades with it; render_buffers.h keeps one per chunk).

#include <cstdint>

#include <Eigen/Core>

namespace cylpose::simulator::internal {

// A point's terms of the paint field (PaintField::Terms): three weights, eight node values.
inline constexpr int kPaintTerms = 11;

// A smooth random field of standard deviation 1 at the nodes of a lattice of spacing 1
// (trilinear value noise, smoothstep weights, node values uniform in [-sqrt 3, sqrt 3]): the
// paint's variation at p / scale. Neighbouring pixels mostly fall in the same lattice cell, and
// a cell spans a few rows: the node values of the cells seen are kept, kCells of them (a pure
// function of the cell: the same values), the last one checked first. A renderer's chunk keeps
// one field across its rows, views and frames.
//
// In two steps, for many points: Terms, a point's smoothstep weights and its cell's node values
// (in point order), into a structure of arrays; then BlendPaint, the trilinear sums of many
// points at once (eight corners a point, a chain of additions each).
class PaintField {
 public:
  explicit PaintField(std::uint64_t key) : key_(key) {}
  // The field of another key (the cells kept are forgotten when it differs).
  void Rekey(std::uint64_t key);

  float operator()(const Eigen::Vector3f& p);
  // Point k's terms into terms[t * stride + k], t = 0..2 the weights along x, y, z and 3..10
  // the corners' node values (corner = i + 2 j + 4 k). Inline: LabShade's AVX2 clone floors
  // in one instruction.
  void Terms(const Eigen::Vector3f& p, float* terms, int stride, int k) {
    const Eigen::Vector3f f = p.array().floor();
    const Eigen::Vector3f w = p - f;
    const Eigen::Vector3f s = w.array().square() * (3.0f - 2.0f * w.array());
    const std::uint64_t x0 = static_cast<std::uint64_t>(static_cast<std::int64_t>(f.x()));
    const std::uint64_t y0 = static_cast<std::uint64_t>(static_cast<std::int64_t>(f.y()));
    const std::uint64_t z0 = static_cast<std::uint64_t>(static_cast<std::int64_t>(f.z()));
    if (last_ < 0 || x0 != cells_[last_].x0 || y0 != cells_[last_].y0 || z0 != cells_[last_].z0) {
      last_ = Find(x0, y0, z0);
    }
    for (int a = 0; a < 3; ++a) terms[a * stride + k] = s[a];
    for (int corner = 0; corner < 8; ++corner) {
      terms[(3 + corner) * stride + k] = cells_[last_].nodes[corner];
    }
  }

 private:
  struct Cell {
    std::uint64_t x0, y0, z0;
    float nodes[8];
  };
  static constexpr int kCells = 256;  // a direct-mapped table
  // The cell's slot, filled with its node values if it held another cell.
  int Find(std::uint64_t x0, std::uint64_t y0, std::uint64_t z0);

  std::uint64_t key_;
  int last_{-1};  // the last cell's slot (an index: a copied field stays whole)
  bool filled_[kCells] = {};
  Cell cells_[kCells];  // each filled before it is read
};

// out[k] = the field at point k of n, from the terms Terms gave (the sum of operator()).
void BlendPaint(int n, const float* terms, int stride, float* out);

}  // namespace cylpose::simulator::internal
