#pragma once
// A noise-free paper-rig frame of the shipped UR5 and model_fit's geometry of it, for the tests of
// model_fit's parts (estimator/internal/model_fit_geometry.h).

#include <Eigen/Core>

#include "core/units.h"
#include "estimator/internal/model_fit_geometry.h"
#include "tests/support/paper_rig.h"

namespace cylpose::testing {

// A posture every paint and the wrist show to the paper's cameras.
inline Eigen::VectorXd ModelFitPosture() {
  Eigen::VectorXd q(6);
  q << DegToRad(20), DegToRad(-70), DegToRad(50), DegToRad(-80), DegToRad(60), 0;
  return q;
}

inline Observation NoiseFreeFrame(const Eigen::VectorXd& q) {
  simulator::Simulator sim = PaperRigSimulator(false, 3);
  return sim.Render(0, q, {}).observation;
}

inline const estimator::model_fit::FitGeometry& Ur5Geometry() {
  static const estimator::model_fit::FitGeometry geometry(Ur5(), estimator::ModelFitOptions{});
  return geometry;
}

}  // namespace cylpose::testing
