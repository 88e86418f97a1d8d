#pragma once
// The dataset directory's layout (DESIGN.md section 5), shared by its writer (simulator/) and
// its reader (estimator/) so that the two cannot drift apart.

#include <string>

namespace cylpose {

// frames/<this>/ for frame `frame`: six digits, zero-padded ("000042").
std::string FrameFolderName(int frame);

}  // namespace cylpose
