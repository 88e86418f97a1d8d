#include "reports/run_identity.h"

#include <algorithm>

#include <nlohmann/json.hpp>

namespace cylpose::reports {
namespace {
using nlohmann::json;

std::string Short(const json& value) {
  std::string text = value.is_null() ? "nothing" : value.dump();
  if (text.size() > 80) text = text.substr(0, 77) + "...";
  return text;
}

std::string Join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

JsonDifference Difference(const json& a, const json& b, const std::string& path) {
  if (a.is_object() && b.is_object()) {
    for (const auto& [key, value] : a.items()) {  // nlohmann::json keeps keys sorted
      const JsonDifference d =
          Difference(value, b.contains(key) ? b.at(key) : json(), Join(path, key));
      if (d.differs) return d;
    }
    for (const auto& [key, value] : b.items()) {
      if (!a.contains(key)) return Difference(json(), value, Join(path, key));
    }
    return {};
  }
  if (a.is_array() && b.is_array()) {
    const size_t n = std::max(a.size(), b.size());
    for (size_t i = 0; i < n; ++i) {
      const JsonDifference d =
          Difference(i < a.size() ? a[i] : json(), i < b.size() ? b[i] : json(),
                     path + "[" + std::to_string(i) + "]");
      if (d.differs) return d;
    }
    return {};
  }
  if (a == b) return {};
  return {true, path, Short(a), Short(b)};
}

}  // namespace

std::string JsonDifference::Describe() const {
  return differs ? (path.empty() ? "the run" : path) + " is " + here + ", not " + there : "";
}

JsonDifference FirstJsonDifference(const std::string& here, const std::string& there) {
  const json a = json::parse(here, nullptr, false), b = json::parse(there, nullptr, false);
  if (a.is_discarded() || b.is_discarded()) {
    if (here == there) return {};
    return {true, "", Short(json(here)), Short(json(there))};
  }
  return Difference(a, b, "");
}

}  // namespace cylpose::reports
