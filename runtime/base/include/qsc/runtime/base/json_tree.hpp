#pragma once
/// A JSON document tree that keeps every number as its source lexeme, so `0.1` stays exactly 1/10.

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace qsc::runtime {

struct JsonMember;

struct JsonNode {
  enum class Kind { kNull, kBool, kNumber, kString, kArray, kObject };

  Kind kind = Kind::kNull;
  std::string text;  // number lexeme, string value, or "true"/"false"
  std::vector<JsonNode> items;
  std::vector<JsonMember> members;  // in document order, duplicates kept

  /// The first member named `key`, or nullptr.
  const JsonNode* Find(std::string_view key) const;
  /// "number", "object", ... for messages.
  std::string_view KindName() const;
};

/// An object's member: its key (first) and value (second). A struct, not a std::pair, since a
/// pair may not hold the still incomplete JsonNode inside JsonNode's own definition.
struct JsonMember {
  std::string first;
  JsonNode second;
};

/// Malformed JSON: where in the document (`$`, `$.system.A[1]`, ...) and what.
class JsonSyntaxError : public std::runtime_error {
 public:
  JsonSyntaxError(std::string json_path, const std::string& message)
      : std::runtime_error(message), json_path_(std::move(json_path)) {}
  const std::string& json_path() const { return json_path_; }

 private:
  std::string json_path_;
};

inline constexpr std::size_t kMaxJsonDepth = 64;

/// Parses a complete JSON text; throws JsonSyntaxError with the byte position on malformed input
/// (also for nesting deeper than kMaxJsonDepth and numbers beyond the range of a double).
JsonNode ParseJsonTree(std::string_view text);

}  // namespace qsc::runtime
