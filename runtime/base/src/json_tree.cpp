#include "qsc/runtime/base/json_tree.hpp"

#include <nlohmann/json.hpp>

namespace qsc::runtime {
namespace {

// Builds the tree from nlohmann's SAX events; only number_float carries the lexeme, integers
// arrive exactly as 64-bit values.
class TreeBuilder : public nlohmann::json_sax<nlohmann::json> {
 public:
  JsonNode root;

  bool null() override { return Add(JsonNode{JsonNode::Kind::kNull, "null", {}, {}}); }
  bool boolean(bool value) override {
    return Add(JsonNode{JsonNode::Kind::kBool, value ? "true" : "false", {}, {}});
  }
  bool number_integer(number_integer_t value) override { return AddNumber(std::to_string(value)); }
  bool number_unsigned(number_unsigned_t value) override { return AddNumber(std::to_string(value)); }
  bool number_float(number_float_t, const string_t& lexeme) override { return AddNumber(lexeme); }
  bool string(string_t& value) override { return Add(JsonNode{JsonNode::Kind::kString, value, {}, {}}); }
  bool binary(binary_t&) override { return false; }
  bool start_object(std::size_t) override { return Open(JsonNode::Kind::kObject); }
  bool key(string_t& name) override {
    pending_key_ = name;
    return true;
  }
  bool end_object() override { return Close(); }
  bool start_array(std::size_t) override { return Open(JsonNode::Kind::kArray); }
  bool end_array() override { return Close(); }
  bool parse_error(std::size_t position, const std::string& last_token,
                   const nlohmann::detail::exception& error) override {
    if (error.id == 406)  // the lexer refuses numbers a double cannot hold
      throw JsonSyntaxError(CurrentPath(), "number " + last_token + " is out of range");
    throw JsonSyntaxError("$", "malformed JSON at byte " + std::to_string(position) + ": " + error.what());
  }

 private:
  bool AddNumber(std::string lexeme) {
    return Add(JsonNode{JsonNode::Kind::kNumber, std::move(lexeme), {}, {}});
  }

  // Returns where the next value goes: the root, an array slot, or an object member.
  JsonNode* Slot() {
    if (stack_.empty()) return &root;
    JsonNode* parent = stack_.back();
    if (parent->kind == JsonNode::Kind::kArray) return &parent->items.emplace_back();
    return &parent->members.emplace_back(JsonMember{pending_key_, JsonNode{}}).second;
  }

  bool Add(JsonNode node) {
    *Slot() = std::move(node);
    return true;
  }

  bool Open(JsonNode::Kind kind) {
    if (stack_.size() >= kMaxJsonDepth)
      throw JsonSyntaxError(CurrentPath(), "nesting deeper than " + std::to_string(kMaxJsonDepth) + " levels");
    JsonNode* node = Slot();
    node->kind = kind;
    stack_.push_back(node);
    return true;
  }

  bool Close() {
    stack_.pop_back();
    return true;
  }

  // Where the next value goes, as a JSON path.
  std::string CurrentPath() const {
    std::string path = "$";
    for (std::size_t i = 0; i < stack_.size(); ++i) {
      const JsonNode* node = stack_[i];
      const bool innermost = i + 1 == stack_.size();
      if (node->kind == JsonNode::Kind::kArray) {
        path += "[" + std::to_string(node->items.size() - (innermost ? 0 : 1)) + "]";
      } else {
        path += "." + (innermost ? pending_key_ : node->members.back().first);
      }
    }
    return path;
  }

  // Pointers stay valid: a container is only appended to while it is the top of the stack.
  std::vector<JsonNode*> stack_;
  std::string pending_key_;
};

}  // namespace

const JsonNode* JsonNode::Find(std::string_view key) const {
  for (const auto& [name, value] : members)
    if (name == key) return &value;
  return nullptr;
}

std::string_view JsonNode::KindName() const {
  switch (kind) {
    case Kind::kNull: return "null";
    case Kind::kBool: return "boolean";
    case Kind::kNumber: return "number";
    case Kind::kString: return "string";
    case Kind::kArray: return "array";
    case Kind::kObject: return "object";
  }
  return "value";
}

JsonNode ParseJsonTree(std::string_view text) {
  TreeBuilder builder;
  nlohmann::json::sax_parse(text.begin(), text.end(), &builder);
  return std::move(builder.root);
}

}  // namespace qsc::runtime
