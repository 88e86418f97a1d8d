#include "estimator/internal/model_fit_geometry.h"

#include <future>

#include "core/error.h"
#include "core/paper_link.h"
#include "core/units.h"
#include "estimator/internal/pcl_stages.h"

namespace cylpose::estimator::model_fit {
double WrapRad(double x) { return std::remainder(x, 2 * kPi); }

Workspace& ThreadWorkspace() {
  thread_local Workspace w;
  return w;
}

FitGeometry::FitGeometry(const robots::KinematicModel& m, ModelFitOptions o)
    : model_(m), options_(std::move(o)) {
  options_.Validate("model_fit options");
  if (model_.num_joints() != kJoints) {
    throw InputError(
        model_.source(), "joints",
        "model_fit needs six movable joints, the model has " + std::to_string(model_.num_joints()));
  }
  lower_ = model_.lower_limits_rad();
  upper_ = model_.upper_limits_rad();
  // The paint each visual carries: a part's paper link 2, 3 or 5 is blue, red or green (the
  // description says which paint is whose); a part of no painted link by its colour, as the
  // camera would see it. A mesh painted in places carries several.
  const std::vector<Eigen::Isometry3d> X_BL0 = model_.LinkPoses(Eigen::VectorXd::Zero(kJoints));
  std::vector<Eigen::Vector3d> axis0, origin0;
  model_.JointAxes(X_BL0, &axis0, &origin0);
  wrist_radius_m_ = 0;
  // The mesh visuals' distance fields take a few tenths of a second each: built side by side
  // (each alone, so the result does not depend on the order).
  std::vector<std::future<robots::SurfaceShape>> shapes;
  for (const robots::ModelVisual& mv : model_.visuals()) {
    shapes.push_back(std::async(
        mv.visual.type == robots::ShapeType::kMesh ? std::launch::async : std::launch::deferred,
        [&mv] { return robots::SurfaceShape::Of(mv.visual); }));
  }
  for (size_t v = 0; v < model_.visuals().size(); ++v) {
    const robots::ModelVisual& mv = model_.visuals()[v];
    FitVisual f;
    f.link = mv.link;
    f.shape = shapes[v].get();
    const std::vector<Eigen::Vector3d> corners = robots::BoundsCorners(mv.visual);
    if (!corners.empty()) {
      Eigen::AlignedBox3d box;
      for (const Eigen::Vector3d& c : corners) box.extend(c);
      f.box_centre = box.center();
      f.box_half = box.sizes() / 2;
    }
    for (const robots::VisualPart& part : robots::PartsOf(mv.visual)) {
      int paint = PaintIndex(part.paper_link);
      if (paint < 0) paint = kUnpainted;
      if (paint == kUnpainted && part.paper_link == 0) {
        const Eigen::Vector3d rgb = 255.0 * part.rgba.head<3>().cwiseMax(0.0).cwiseMin(1.0);
        paint = PaintClass(ClassifyColour(static_cast<std::uint8_t>(std::lround(rgb.x())),
                                          static_cast<std::uint8_t>(std::lround(rgb.y())),
                                          static_cast<std::uint8_t>(std::lround(rgb.z())),
                                          options_.start.colour));
      }
      f.paints[paint] = true;
    }
    for (int j = 0; j < kJoints; ++j) {
      f.moved_by[j] = model_.MovedBy(f.link, j);
      f.moved = f.moved || f.moved_by[j];
    }
    f.mask = static_cast<int>(std::find(masks_.begin(), masks_.end(), f.moved_by) - masks_.begin());
    if (f.mask == static_cast<int>(masks_.size())) masks_.push_back(f.moved_by);
    visuals_.push_back(f);
    if (!f.shape.has_distance()) continue;
    for (int paint = 0; paint < 4; ++paint) {
      if (f.paints[paint]) of_paint_[paint].push_back(static_cast<int>(v));
    }
    if (f.moved) {
      for (int paint = 0; paint < 4; ++paint) {
        if (f.paints[paint]) by_paint_[paint].push_back(static_cast<int>(v));
      }
    } else {
      static_visuals_.push_back(static_cast<int>(v));
    }
    if (f.moved_by[3]) {
      wrist_visuals_.push_back(static_cast<int>(v));
      // How far the wrist's surfaces reach from joint 5's origin (on joint 4's axis, so q4 and
      // q5 keep the distance; q6 changes it by less than the gate added below).
      const Eigen::Isometry3d X_BG = X_BL0[f.link] * mv.visual.X_LG;
      for (const Eigen::Vector3d& corner : corners) {
        wrist_radius_m_ = std::max(wrist_radius_m_, (X_BG * corner - origin0[4]).norm());
      }
    }
  }
  wrist_radius_m_ += options_.gates_m.front();
}

std::vector<Eigen::Isometry3d> FitGeometry::GeometryFromBase(
    const std::vector<Eigen::Isometry3d>& X_BL) const {
  std::vector<Eigen::Isometry3d> X_GB(visuals_.size());
  for (size_t v = 0; v < visuals_.size(); ++v) {
    X_GB[v] = (X_BL[visuals_[v].link] * model_.visuals()[v].visual.X_LG).inverse();
  }
  return X_GB;
}

Eigen::Matrix<double, 6, 6> FitGeometry::Forms(const std::vector<Eigen::Isometry3d>& X_BL) const {
  std::vector<Eigen::Vector3d> a, o;
  model_.JointAxes(X_BL, &a, &o);
  Eigen::Matrix<double, 6, 6> forms;
  for (int j = 0; j < kJoints; ++j)
    forms.row(j) << -a[j].transpose(), -o[j].cross(a[j]).transpose();
  return forms;
}

void FitGeometry::Sigmas(const Workspace& w, Residuals* r) const {
  r->sigma.resize(w.p_B.size());
  for (size_t i = 0; i < w.p_B.size(); ++i) {
    r->sigma[i] = NormalSigma(w.p_B[i], w.eye_B[i], r->n_B[i]);
  }
}

void FitGeometry::Distances(const std::vector<Eigen::Vector3d>& p_B, const std::vector<int>& visual,
                            const Eigen::VectorXd& q, Derivatives want, Residuals* r) const {
  const std::vector<Eigen::Isometry3d> X_BL = model_.LinkPoses(q);
  const std::vector<Eigen::Isometry3d> X_GB = GeometryFromBase(X_BL);
  const bool normals = want != Derivatives::kNone, rows = want == Derivatives::kJacobian;
  std::array<Eigen::Vector3d, kJoints> axis, moment;  // the joint axes' Pluecker coordinates
  if (normals) {
    r->forms = Forms(X_BL);
    for (int j = 0; j < kJoints; ++j) {  // the forms are their negations
      axis[j] = -r->forms.row(j).head<3>().transpose();
      moment[j] = -r->forms.row(j).tail<3>().transpose();
    }
    r->n_B.resize(p_B.size());
  }
  if (rows) r->J.resize(kJoints * p_B.size());  // every entry written below
  r->d.resize(p_B.size());
  Eigen::Vector3d n_G;
  for (size_t i = 0; i < p_B.size(); ++i) {
    const int v = visual[i];
    r->d[i] = Distance(v, X_GB, p_B[i], &n_G);
    if (!normals) continue;
    const Eigen::Vector3d n_B = X_GB[v].linear().transpose() * n_G;
    r->n_B[i] = n_B;
    if (!rows) continue;
    // -n . (w x (p - o)) = -w . (p x n) - n . (o x w): one cross product per point.
    const Eigen::Vector3d m = p_B[i].cross(n_B);
    double* row = &r->J[kJoints * i];
    for (int j = 0; j < kJoints; ++j) {
      row[j] = visuals_[v].moved_by[j] ? -axis[j].dot(m) - n_B.dot(moment[j]) : 0.0;
    }
  }
}

std::array<int, kJoints> FitGeometry::Informative(const Residuals& r) const {
  // Without a branch per coefficient (a coin toss for the wrist's joints), the threshold in a
  // local: the counts' stores could alias the options, which every coefficient would reload.
  const double least = options_.informative_m_per_rad;
  const double* J = r.J.data();
  std::array<int, kJoints> count{};
  for (size_t i = 0; i < r.d.size(); ++i, J += kJoints) {
    for (int j = 0; j < kJoints; ++j) count[j] += std::abs(J[j]) >= least;
  }
  return count;
}

}  // namespace cylpose::estimator::model_fit
