#pragma once
// What was built: the project's version (CMakeLists.txt's project()) and the git commit of the
// tree it was built from (12 hex digits, "+dirty" with uncommitted changes, "unknown" outside a
// checkout), as `cylpose --version` and the Python module's __version__ say them.

namespace cylpose {

const char* Version();
const char* GitCommit();

}  // namespace cylpose
