#include "harness/fingerprint.h"

#include <cstdint>

#include <nlohmann/json.hpp>

namespace cylpose::harness {

std::string RunFingerprint(const scenarios::Scenario& scenario, int num_frames,
                           const std::vector<std::string>& methods, const std::string& impl,
                           const reports::Shard& shard) {
  std::uint64_t hash = 1469598103934665603ULL;  // FNV-1a over the postures' bytes
  for (int f = 0; f < num_frames; ++f) {
    const Eigen::VectorXd& q = scenario.postures_rad[f];
    const auto* bytes = reinterpret_cast<const unsigned char*>(q.data());
    for (size_t i = 0; i < q.size() * sizeof(double); ++i)
      hash = (hash ^ bytes[i]) * 1099511628211ULL;
  }
  nlohmann::json j;
  j["scenario"] = scenario.name;
  j["seed"] = scenario.seed;
  j["frames"] = num_frames;
  j["postures_fnv1a"] = hash;
  j["methods"] = methods;
  j["implementation"] = impl;
  j["shard"] = std::to_string(shard.index) + "/" + std::to_string(shard.count);
  return j.dump();
}

}  // namespace cylpose::harness
