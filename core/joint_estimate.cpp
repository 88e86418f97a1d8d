#include "core/joint_estimate.h"

namespace cylpose {

const char* ToString(JointStatus status) {
  switch (status) {
    case JointStatus::kMeasured:
      return "measured";
    case JointStatus::kCompensated:
      return "compensated";
    case JointStatus::kUnmeasurable:
      return "unmeasurable";
  }
  return "unmeasurable";
}

}  // namespace cylpose
