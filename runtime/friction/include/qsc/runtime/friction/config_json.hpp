#pragma once
// Reading the JSON configs of the runtime (testbed, cascade): keys and numbers checked, errors
// as ConfigError naming the JSON path.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "qsc/runtime/base/json_tree.hpp"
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

namespace config_detail {
// A key given twice in one object: nlohmann-json would keep the last silently.
inline void RefuseDuplicateKeys(const JsonNode& node, const std::string& path) {
  std::set<std::string_view> seen;
  for (const JsonMember& member : node.members) {
    if (!seen.insert(member.first).second) throw ConfigError(path + "." + member.first + ": duplicate key");
    RefuseDuplicateKeys(member.second, path + "." + member.first);
  }
  for (std::size_t i = 0; i < node.items.size(); ++i) RefuseDuplicateKeys(node.items[i], path + "[" + std::to_string(i) + "]");
}
}  // namespace config_detail

/// Parses a config text: ConfigError for malformed JSON, and for a key given twice in an object.
inline nlohmann::json ParseConfigJson(const std::string& text) {
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(std::string("$: malformed JSON: ") + e.what());
  }
  try {
    config_detail::RefuseDuplicateKeys(ParseJsonTree(text), "$");
  } catch (const JsonSyntaxError& e) {  // beyond qsc's nesting or number limits
    throw ConfigError(e.json_path() + ": " + e.what());
  }
  return root;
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
