#include "core/dataset_layout.h"

#include <iomanip>
#include <sstream>

namespace cylpose {

std::string FrameFolderName(int frame) {
  std::ostringstream name;
  name << std::setw(6) << std::setfill('0') << frame;
  return name.str();
}

}  // namespace cylpose
