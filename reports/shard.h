#pragma once
// A shard of an evaluation: every count-th frame starting at index, one job of an array of count
// (evaluate --shard i/N; merged back by `merge`).

#include <string>

namespace cylpose::reports {

struct Shard {
  int index{0};
  int count{1};
  bool Contains(int frame) const { return frame % count == index; }
};

// "i/N" with 0 <= i < N; InputError naming `option` otherwise.
Shard ParseShard(const std::string& text, const std::string& option);

}  // namespace cylpose::reports
