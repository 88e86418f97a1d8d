#include "reports/shard.h"

#include <cstdio>

#include "core/error.h"

namespace cylpose::reports {

Shard ParseShard(const std::string& text, const std::string& option) {
  Shard s;
  int used = 0;
  if (std::sscanf(text.c_str(), "%d/%d%n", &s.index, &s.count, &used) != 2 ||
      used != static_cast<int>(text.size()) || s.count < 1 || s.index < 0 || s.index >= s.count) {
    throw InputError(option, "", "'" + text + "' is not i/N with 0 <= i < N");
  }
  return s;
}

}  // namespace cylpose::reports
