#pragma once
// Reading the JSON configs of the runtime (testbed, cascade): keys and numbers checked, errors
// as ConfigError naming the JSON path.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "qsc/runtime/friction/testbed.hpp"

namespace qsc::runtime::friction {

/// The text of a config file; ConfigError "cannot open <file>" when it cannot be read.
inline std::string ConfigText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in || std::filesystem::is_directory(path)) throw ConfigError("cannot open " + path.string());
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

inline void AllowedKeys(const nlohmann::json& object, const std::string& path, const std::set<std::string>& keys) {
  if (!object.is_object()) throw ConfigError(path + ": expected an object");
  for (const auto& [key, value] : object.items())
    if (!keys.count(key)) throw ConfigError(path + "." + key + ": unknown key");
}

inline double Positive(const nlohmann::json& object, const std::string& path, const char* key, double fallback, bool allow_zero = false) {
  if (!object.contains(key)) return fallback;
  const nlohmann::json& v = object.at(key);
  if (!v.is_number()) throw ConfigError(path + "." + key + ": expected a number");
  const double x = v.get<double>();
  if (!std::isfinite(x) || x < 0 || (!allow_zero && x == 0))
    throw ConfigError(path + "." + key + ": must be " + (allow_zero ? "non-negative" : "positive") + ", found " + v.dump());
  return x;
}

}  // namespace qsc::runtime::friction
