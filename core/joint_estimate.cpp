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

bool ParseJointStatus(const std::string& text, JointStatus* status) {
  for (JointStatus s :
       {JointStatus::kMeasured, JointStatus::kCompensated, JointStatus::kUnmeasurable}) {
    if (text == ToString(s)) {
      *status = s;
      return true;
    }
  }
  return false;
}

}  // namespace cylpose
