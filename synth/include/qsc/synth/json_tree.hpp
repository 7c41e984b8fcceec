#pragma once
/// A JSON document tree that keeps every number as its source lexeme, so `0.1` stays exactly 1/10.

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace qsc::synth {

struct JsonNode {
  enum class Kind { kNull, kBool, kNumber, kString, kArray, kObject };

  Kind kind = Kind::kNull;
  std::string text;  // number lexeme, string value, or "true"/"false"
  std::vector<JsonNode> items;
  std::vector<std::pair<std::string, JsonNode>> members;  // in document order, duplicates kept

  /// The first member named `key`, or nullptr.
  const JsonNode* Find(std::string_view key) const;
  /// "number", "object", ... for messages.
  std::string_view KindName() const;
};

class JsonSyntaxError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parses a complete JSON text; throws JsonSyntaxError with the byte position on malformed input.
JsonNode ParseJsonTree(std::string_view text);

}  // namespace qsc::synth
