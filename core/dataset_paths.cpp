#include "core/dataset_paths.h"

#include <algorithm>
#include <iomanip>
#include <sstream>

namespace cylpose {

std::string FrameFolderName(int frame) {
  std::ostringstream name;
  name << std::setw(6) << std::setfill('0') << frame;
  return name.str();
}

bool ParseFrameFolderName(const std::string& name, int* frame) {
  // Nine digits at most: the number fits an int.
  if (name.empty() || name.size() > 9 ||
      !std::all_of(name.begin(), name.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return false;
  }
  *frame = std::stoi(name);
  return true;
}

}  // namespace cylpose
