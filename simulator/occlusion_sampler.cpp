#include "simulator/occlusion_sampler.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/units.h"
#include "simulator/random.h"

namespace cylpose::simulator {
namespace {

// Consecutive uniform draws of one stream.
class Draws {
 public:
  explicit Draws(std::uint64_t key) : rng_(key) {}
  double U() { return rng_.Uniform(next_++); }
  double U(double lo, double hi) { return lo + (hi - lo) * U(); }
  int Index(int n) { return std::min(n - 1, static_cast<int>(U() * n)); }

 private:
  CounterRng rng_;
  std::uint64_t next_{0};
};

// An upright box or cylinder from the floor (or a table top) at `bottom_z` up to `top_z`.
Occluder Standing(OccluderShape shape, const Eigen::Vector2d& xy, double bottom_z, double top_z,
                  double half_a, double half_b, double yaw, const Eigen::Vector3d& rgb) {
  const double h = std::max(top_z - bottom_z, 0.02);
  return Upright(shape, Eigen::Vector3d(xy.x(), xy.y(), bottom_z), yaw,
                 Eigen::Vector3d(2 * half_a, 2 * half_b, h), rgb);
}

// Axis-aligned bounds of an occluder in B.
Eigen::AlignedBox3d Bounds(const Occluder& o) {
  const Eigen::Matrix3d R = o.X_BO.linear();
  const Eigen::Vector3d c = o.X_BO.translation();
  Eigen::Vector3d half;
  switch (o.shape) {
    case OccluderShape::kBox:
      half = R.cwiseAbs() * (o.box_size_m / 2);
      break;
    case OccluderShape::kSphere:
      half = Eigen::Vector3d::Constant(o.radius_m);
      break;
    default:  // cylinder, capsule: the axis' extent, widened by the radius (the capsule's caps)
      half = (R.col(2) * (o.length_m / 2)).cwiseAbs() + Eigen::Vector3d::Constant(o.radius_m);
  }
  return Eigen::AlignedBox3d(c - half, c + half);
}

// Whether the ray origin + s dir (unit dir), 0 < s < s_max, meets the occluder's primitive.
bool Blocks(const Occluder& o, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
            double s_max) {
  const Eigen::Vector3d p = o.X_BO.inverse() * origin;  // in O
  const Eigen::Vector3d d = o.X_BO.linear().transpose() * dir;
  double lo = 0, hi = s_max;
  auto slab = [&](double p0, double d0, double half) {
    if (std::abs(d0) < 1e-12) return std::abs(p0) <= half;
    double a = (-half - p0) / d0, b = (half - p0) / d0;
    if (a > b) std::swap(a, b);
    lo = std::max(lo, a);
    hi = std::min(hi, b);
    return lo <= hi;
  };
  switch (o.shape) {
    case OccluderShape::kBox:
      return slab(p.x(), d.x(), o.box_size_m.x() / 2) && slab(p.y(), d.y(), o.box_size_m.y() / 2) &&
             slab(p.z(), d.z(), o.box_size_m.z() / 2);
    case OccluderShape::kCylinder: {
      if (!slab(p.z(), d.z(), o.length_m / 2)) return false;
      const double a = d.x() * d.x() + d.y() * d.y();
      const double b = p.x() * d.x() + p.y() * d.y();
      const double c = p.x() * p.x() + p.y() * p.y() - o.radius_m * o.radius_m;
      if (a < 1e-12) return c <= 0;
      const double disc = b * b - a * c;
      if (disc < 0) return false;
      const double root = std::sqrt(disc);
      lo = std::max(lo, (-b - root) / a);
      hi = std::min(hi, (-b + root) / a);
      return lo <= hi;
    }
    default: {  // capsule, sphere: the distance from the ray's segment to the axis' segment
      const double h = o.shape == OccluderShape::kSphere ? 0.0 : o.length_m / 2;
      // Closest points of p + s d (s in [0, s_max]) and (0, 0, z) (z in [-h, h]) (Ericson
      // 5.1.9, unit directions); z is re-fitted to the last s, which can only bring them closer.
      const double dz = d.z(), pz = p.z(), d_p = d.dot(p);
      const double denom = 1 - dz * dz;
      double s = denom > 1e-12 ? std::clamp((dz * pz - d_p) / denom, 0.0, s_max) : 0.0;
      double z = std::clamp(pz + s * dz, -h, h);
      s = std::clamp(z * dz - d_p, 0.0, s_max);
      z = std::clamp(pz + s * dz, -h, h);
      return (p + s * d - Eigen::Vector3d(0, 0, z)).squaredNorm() <= o.radius_m * o.radius_m;
    }
  }
}

// The rays that hit the link without the drawn occluders, as unit directions and distances.
struct SightRays {
  Eigen::Vector3d origin;
  std::vector<Eigen::Vector3d> dirs;
  std::vector<double> range;
};

// How many of `rays` no occluder of `drawn` blocks before the link.
int VisibleRays(const std::vector<SightRays>& rays, const std::vector<Occluder>& drawn) {
  int visible = 0;
  for (const SightRays& view : rays) {
    // A ray can meet a part only within its bounding sphere's cone from the camera.
    struct Cone {
      const Occluder* o;
      Eigen::Vector3d axis;
      double cos_half;
    };
    std::vector<Cone> cones;
    for (const Occluder& o : drawn) {
      const Eigen::AlignedBox3d b = Bounds(o);
      const Eigen::Vector3d to = b.center() - view.origin;
      const double radius = b.sizes().norm() / 2, dist = to.norm();
      cones.push_back({&o, to / std::max(dist, 1e-9),
                       dist > radius ? std::sqrt(1 - (radius / dist) * (radius / dist)) : -1.0});
    }
    for (size_t i = 0; i < view.dirs.size(); ++i) {
      bool blocked = false;
      for (const Cone& cone : cones) {
        if (view.dirs[i].dot(cone.axis) < cone.cos_half) continue;
        if (Blocks(*cone.o, view.origin, view.dirs[i], view.range[i] * (1 - 1e-4))) {
          blocked = true;
          break;
        }
      }
      visible += !blocked;
    }
  }
  return visible;
}

Eigen::Vector3d Clamp01(const Eigen::Vector3d& rgb) { return rgb.cwiseMax(0.0).cwiseMin(1.0); }

// A colour: with chance `confusers` one of the paint colours, else a dull one, either a little
// lighter or darker.
Eigen::Vector3d DrawColour(Draws& draws, double confusers,
                           const std::vector<Eigen::Vector3d>& paint) {
  static const Eigen::Vector3d kDull[] = {{0.45, 0.42, 0.38}, {0.35, 0.33, 0.30},
                                          {0.60, 0.58, 0.55}, {0.50, 0.40, 0.30},
                                          {0.25, 0.25, 0.28}, {0.70, 0.68, 0.62}};
  const bool paint_hue = !paint.empty() && draws.U() < confusers;
  const Eigen::Vector3d base =
      paint_hue ? paint[draws.Index(static_cast<int>(paint.size()))] : kDull[draws.Index(6)];
  return Clamp01(base * draws.U(0.85, 1.1));
}

// One occluder of `kind` (several parts) on the sight line from `camera` to `target`.
void DrawOccluder(OccluderKind kind, const Eigen::Vector3d& camera, const Eigen::Vector3d& target,
                  double floor_z, double confusers, const std::vector<Eigen::Vector3d>& paint,
                  Draws& draws, std::vector<Occluder>* out) {
  const Eigen::Vector3d to_camera = camera - target;
  Eigen::Vector3d side = to_camera.cross(Eigen::Vector3d::UnitZ());
  side = side.norm() > 1e-9 ? side.normalized() : Eigen::Vector3d::UnitX();
  const double yaw = draws.U(0, kPi);
  switch (kind) {
    case OccluderKind::kBox:
    case OccluderKind::kCylinder: {
      const bool box = kind == OccluderKind::kBox;
      const double a = box ? draws.U(0.05, 0.3) : draws.U(0.03, 0.2);
      const double b = box ? draws.U(0.05, 0.3) : a;
      const Eigen::Vector3d at =
          target + draws.U(0.2, 0.7) * to_camera + draws.U(-1, 1) * std::max(a, b) * side;
      const double top = std::max(at.z() + draws.U(-0.25, 0.25), floor_z + 0.1);
      out->push_back(Standing(box ? OccluderShape::kBox : OccluderShape::kCylinder, at.head<2>(),
                              floor_z, top, a, b, yaw, DrawColour(draws, confusers, paint)));
      return;
    }
    case OccluderKind::kPerson: {
      const Eigen::Vector3d at =
          target + draws.U(0.2, 0.7) * to_camera + draws.U(-1, 1) * 0.3 * side;
      const double facing = std::atan2(target.y() - at.y(), target.x() - at.x());
      const auto parts =
          HumanOperator(FeetFrame(at.x(), at.y(), floor_z, facing + draws.U(-0.5, 0.5)),
                        draws.U(1.55, 1.95), DrawColour(draws, confusers, paint));
      out->insert(out->end(), parts.begin(), parts.end());
      return;
    }
    case OccluderKind::kTable: {
      const Eigen::Vector3d at =
          target + draws.U(0.2, 0.7) * to_camera + draws.U(-1, 1) * 0.2 * side;
      const Eigen::Vector2d size(draws.U(0.6, 1.2), draws.U(0.4, 0.8));
      const double height = std::clamp(at.z() - floor_z - draws.U(0.0, 0.4), 0.45, 1.1);
      const Eigen::Isometry3d X_BF = FeetFrame(at.x(), at.y(), floor_z, yaw);
      const auto table = Table(X_BF, size, height, DrawColour(draws, 0.0, paint));
      out->insert(out->end(), table.begin(), table.end());
      const int objects = 1 + draws.Index(3);
      for (int k = 0; k < objects; ++k) {
        const bool box = draws.U() < 0.5;
        const double a = draws.U(0.03, 0.12), b = box ? draws.U(0.03, 0.12) : a;
        // The first object under the sight line, the others anywhere on the top.
        const Eigen::Vector3d on_top =
            k == 0 ? Eigen::Vector3d(at.x(), at.y(), 0)
                   : X_BF * Eigen::Vector3d(draws.U(-0.5, 0.5) * (size.x() - 2 * a),
                                            draws.U(-0.5, 0.5) * (size.y() - 2 * b), 0);
        const double bottom = floor_z + height;
        out->push_back(Standing(box ? OccluderShape::kBox : OccluderShape::kCylinder,
                                on_top.head<2>(), bottom, bottom + draws.U(0.05, 0.5), a, b,
                                draws.U(0, kPi), DrawColour(draws, confusers, paint)));
      }
      return;
    }
    case OccluderKind::kArm: {
      const Eigen::Vector3d hand =
          target + draws.U(0.1, 0.35) * to_camera + draws.U(-1, 1) * 0.1 * side;
      const double height = draws.U(1.55, 1.95), s = height / 1.75;
      const double facing = draws.U(0, 2 * kPi);
      const Eigen::Vector2d w(std::cos(facing), std::sin(facing));
      // The right shoulder 0.9 of the arm's reach from the hand, straight or as near as it gets.
      const double reach = 0.9 * 0.58 * s;
      const double dz = hand.z() - (floor_z + 1.42 * s);
      const double across = std::sqrt(std::max(0.0, reach * reach - dz * dz));
      const Eigen::Vector2d shoulder = hand.head<2>() - across * w;
      const Eigen::Vector2d right(w.y(), -w.x());  // F's -y
      const Eigen::Vector2d feet = shoulder - 0.26 * s * right;
      const auto parts = ReachingOperator(FeetFrame(feet.x(), feet.y(), floor_z, facing), height,
                                          DrawColour(draws, confusers, paint), hand);
      out->insert(out->end(), parts.begin(), parts.end());
      return;
    }
  }
}

}  // namespace

bool ParseOccluderKind(const std::string& name, OccluderKind* kind) {
  for (OccluderKind k : {OccluderKind::kBox, OccluderKind::kCylinder, OccluderKind::kPerson,
                         OccluderKind::kTable, OccluderKind::kArm}) {
    if (name == OccluderKindName(k)) {
      *kind = k;
      return true;
    }
  }
  return false;
}

const char* MeasureName(OcclusionTarget::Measure measure) {
  return measure == OcclusionTarget::Measure::kVisibleFraction ? "visible_fraction"
                                                               : "occluded_fraction";
}

const char* OccluderKindName(OccluderKind kind) {
  switch (kind) {
    case OccluderKind::kBox:
      return "box";
    case OccluderKind::kCylinder:
      return "cylinder";
    case OccluderKind::kPerson:
      return "person";
    case OccluderKind::kTable:
      return "table";
    case OccluderKind::kArm:
      return "arm";
  }
  return "?";
}

std::vector<Eigen::Vector3d> PaintColours(const Scene& scene) {
  std::vector<Eigen::Vector3d> out;
  for (PaperLink link : kPaintedLinks) {
    for (int o = 0; o < scene.num_objects(); ++o) {
      if (scene.object(o).label == Number(link)) {
        out.push_back(scene.object(o).rgb.cast<double>());
        break;
      }
    }
  }
  return out;
}

OcclusionDraw DrawOcclusion(Simulator& sim, int frame, const Eigen::VectorXd& q_rad,
                            const OcclusionTarget& target, const std::vector<Occluder>& fixed,
                            const std::vector<Eigen::Vector3d>& paint_rgb) {
  // The link's rays with the fixed occluders alone, and the bounds the draws must keep clear of.
  std::vector<LinkRays> link_rays;
  const FrameTruth base = sim.LinkVisibility(frame, q_rad, fixed, target.link, &link_rays);
  const int alone = base.links[target.link].alone_pixels;
  const int unoccluded = base.links[target.link].visible_pixels;
  // The target's measure of a draw that leaves `visible` of the link's pixels.
  const bool occluded_measure = target.measure == OcclusionTarget::Measure::kOccludedFraction;
  auto measure = [&](int visible, int alone_pixels) {
    if (occluded_measure) {
      return unoccluded > 0 ? 1 - static_cast<double>(visible) / unoccluded
                            : std::numeric_limits<double>::quiet_NaN();
    }
    return alone_pixels > 0 ? static_cast<double>(visible) / alone_pixels : 0.0;
  };
  std::vector<SightRays> rays(link_rays.size());
  for (size_t c = 0; c < link_rays.size(); ++c) {
    rays[c].origin = link_rays[c].origin_B.cast<double>();
    for (size_t i = 0; i < link_rays[c].dirs_B.size(); ++i) {
      const Eigen::Vector3d d = link_rays[c].dirs_B[i].cast<double>();
      rays[c].dirs.push_back(d.normalized());
      rays[c].range.push_back(link_rays[c].t[i] * d.norm());
    }
  }
  std::vector<Eigen::AlignedBox3d> robot;
  const Scene& scene = sim.scene();
  for (int label = 1; label <= kLabelPedestal; ++label) {
    const std::vector<Eigen::Vector3d> corners =
        scene.LabelBoundsCorners(static_cast<std::uint8_t>(label));
    for (size_t k = 0; k + 8 <= corners.size(); k += 8) {
      Eigen::AlignedBox3d box;
      for (size_t j = k; j < k + 8; ++j) box.extend(corners[j]);
      robot.push_back(Eigen::AlignedBox3d(box.min().array() - 0.02, box.max().array() + 0.02));
    }
  }
  const double floor_z = scene.floor().z_m;
  const int num_views = static_cast<int>(rays.size());

  OcclusionDraw out;
  // Out of reach from the start: nothing of the link to hide, or (occluders only take pixels
  // from a link, but for the few rays a grazing hit re-casts) less of it than the band asks.
  if ((occluded_measure && unoccluded == 0) ||
      (!occluded_measure && measure(unoccluded, alone) < target.lo - 0.02)) {
    return out;
  }
  std::vector<Occluder> drawn;
  for (out.tries = 1; out.tries <= target.max_tries; ++out.tries) {
    Draws draws(StreamKey(target.seed, 0x0CC1D3ULL, static_cast<std::uint64_t>(frame),
                          static_cast<std::uint64_t>(out.tries)));
    drawn.clear();
    const int count = draws.U() < 0.35 ? 2 : 1;
    int camera = draws.Index(std::max(num_views, 1));
    for (int k = 0; k < count && num_views > 0; ++k, camera = (camera + 1) % num_views) {
      // Aim at a point of the link this camera sees, or another camera's when it sees none.
      int view = camera;
      for (int step = 0; step < num_views && rays[view].dirs.empty(); ++step) {
        view = (view + 1) % num_views;
      }
      const SightRays& r = rays[view];
      const Eigen::Vector3d camera_B = rays[camera].origin;
      Eigen::Vector3d aim;
      if (r.dirs.empty()) {  // the link is out of every view: aim at its bounds' middle
        const auto corners = scene.LabelBoundsCorners(static_cast<std::uint8_t>(target.link));
        aim = Eigen::Vector3d::Zero();
        for (const auto& p : corners) aim += p / static_cast<double>(corners.size());
      } else {
        const int i = draws.Index(static_cast<int>(r.dirs.size()));
        aim = r.origin + r.range[i] * r.dirs[i];
      }
      DrawOccluder(target.kinds[draws.Index(static_cast<int>(target.kinds.size()))], camera_B, aim,
                   floor_z, target.confusers, paint_rgb, draws, &drawn);
    }
    // Placement: clear of the robot, of every camera, above the floor.
    bool placed = true;
    for (const Occluder& o : drawn) {
      const Eigen::AlignedBox3d b = Bounds(o);
      for (const auto& box : robot) placed = placed && !b.intersects(box);
      for (const SightRays& r : rays) placed = placed && b.exteriorDistance(r.origin) > 0.1;
      placed = placed && b.min().z() > floor_z - 0.01;
    }
    if (!placed) continue;
    const double estimate = measure(VisibleRays(rays, drawn), alone);
    if (!(estimate >= target.lo - 0.05 && estimate <= target.hi + 0.05)) continue;
    std::vector<Occluder> all = fixed;
    all.insert(all.end(), drawn.begin(), drawn.end());
    ++out.exact_checks;
    const LinkTruth exact = sim.LinkVisibility(frame, q_rad, all, target.link).links[target.link];
    const double achieved = measure(exact.visible_pixels, exact.alone_pixels);
    if (achieved >= target.lo && achieved <= target.hi) {
      out.found = true;
      out.occluders = std::move(all);
      out.visible_fraction = exact.visible_fraction;
      out.occluded_fraction =
          unoccluded > 0 ? 1 - static_cast<double>(exact.visible_pixels) / unoccluded : 0.0;
      return out;
    }
  }
  out.tries = target.max_tries;
  return out;
}

}  // namespace cylpose::simulator
