#include "qsc/synth/model/spec.hpp"

#include <unistd.h>

#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>

#include "qsc/runtime/base/json_tree.hpp"
#include "qsc/runtime/simulation/system.hpp"

namespace qsc::synth {
namespace {

using runtime::JsonNode;
using runtime::JsonSyntaxError;
using runtime::ParseJsonTree;

std::string Indexed(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

std::string Member(const std::string& path, std::string_view key) {
  return path + "." + std::string(key);
}

// Checks the members of an object against the keys it may have; returns the members by name.
const JsonNode& ExpectObject(const JsonNode& node, const std::string& path,
                             std::initializer_list<std::string_view> allowed) {
  if (node.kind != JsonNode::Kind::kObject)
    throw SpecError(path, "expected an object, found " + std::string(node.KindName()));
  std::set<std::string> seen;
  for (const auto& [key, value] : node.members) {
    bool known = false;
    for (std::string_view a : allowed) known = known || key == a;
    if (!known) {
      std::string list;
      for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      throw SpecError(Member(path, key), "unknown key (allowed here: " + list + ")");
    }
    if (!seen.insert(key).second) throw SpecError(Member(path, key), "duplicate key");
  }
  return node;
}

const JsonNode& Require(const JsonNode& object, const std::string& path, std::string_view key) {
  const JsonNode* node = object.Find(key);
  if (node == nullptr) throw SpecError(Member(path, key), "missing required key");
  return *node;
}

Rational ReadNumber(const JsonNode& node, const std::string& path) {
  if (node.kind != JsonNode::Kind::kNumber && node.kind != JsonNode::Kind::kString)
    throw SpecError(path, "expected a number (or a string such as \"1/3\"), found " +
                              std::string(node.KindName()));
  std::optional<Rational> value = ParseRational(node.text);
  if (!value) throw SpecError(path, "not an exact finite number: \"" + node.text + "\"");
  // Tables and the runtime carry the data as doubles too: keep far inside their range.
  static const Rational kHuge(Integer(1) * Integer("1" + std::string(300, '0')));
  static const Rational kTiny = 1 / kHuge;
  if (abs(*value) > kHuge || (*value != 0 && abs(*value) < kTiny))
    throw SpecError(path, "magnitude of " + node.text + " is outside [1e-300, 1e300]");
  return *value;
}

const JsonNode& ExpectArray(const JsonNode& node, const std::string& path) {
  if (node.kind != JsonNode::Kind::kArray)
    throw SpecError(path, "expected an array, found " + std::string(node.KindName()));
  return node;
}

RationalVector ReadVector(const JsonNode& node, const std::string& path, std::size_t length) {
  ExpectArray(node, path);
  if (node.items.size() != length)
    throw SpecError(path, "expected " + std::to_string(length) + (length == 1 ? " entry" : " entries") + ", found " +
                              std::to_string(node.items.size()));
  RationalVector values;
  for (std::size_t i = 0; i < length; ++i) values.push_back(ReadNumber(node.items[i], Indexed(path, i)));
  return values;
}

void RequirePositive(const RationalVector& values, const std::string& path) {
  for (std::size_t i = 0; i < values.size(); ++i)
    if (values[i] <= 0)
      throw SpecError(Indexed(path, i), "must be positive, found " + ToString(values[i]));
}

RationalMatrix ReadMatrix(const JsonNode& node, const std::string& path, std::optional<std::size_t> rows,
                          std::optional<std::size_t> columns) {
  ExpectArray(node, path);
  if (node.items.empty()) throw SpecError(path, "expected a non-empty matrix (array of rows)");
  if (rows && node.items.size() != *rows)
    throw SpecError(path, "expected " + std::to_string(*rows) + " rows, found " +
                              std::to_string(node.items.size()));
  RationalMatrix matrix;
  for (std::size_t r = 0; r < node.items.size(); ++r) {
    const std::string row_path = Indexed(path, r);
    ExpectArray(node.items[r], row_path);
    if (!columns) columns = node.items[r].items.size();
    if (*columns == 0) throw SpecError(row_path, "expected a non-empty row");
    matrix.push_back(ReadVector(node.items[r], row_path, *columns));
  }
  return matrix;
}

Box ReadBox(const JsonNode& node, const std::string& path, std::size_t n, bool allow_hypercube) {
  if (allow_hypercube && node.kind == JsonNode::Kind::kObject && node.Find("hypercube")) {
    ExpectObject(node, path, {"hypercube"});
    const Rational h = ReadNumber(*node.Find("hypercube"), Member(path, "hypercube"));
    if (h <= 0) throw SpecError(Member(path, "hypercube"), "half-width must be positive, found " + ToString(h));
    return Box{RationalVector(n, -h), RationalVector(n, h)};
  }
  if (allow_hypercube)
    ExpectObject(node, path, {"hypercube", "lower", "upper"});
  else
    ExpectObject(node, path, {"lower", "upper"});
  Box box{ReadVector(Require(node, path, "lower"), Member(path, "lower"), n),
          ReadVector(Require(node, path, "upper"), Member(path, "upper"), n)};
  for (std::size_t i = 0; i < n; ++i)
    if (box.lower[i] > box.upper[i])
      throw SpecError(Indexed(Member(path, "lower"), i),
                      "lower bound " + ToString(box.lower[i]) + " exceeds upper bound " +
                          ToString(box.upper[i]));
  return box;
}

bool BoxInside(const Box& inner, const Box& outer) {
  for (std::size_t i = 0; i < inner.lower.size(); ++i)
    if (inner.lower[i] < outer.lower[i] || inner.upper[i] > outer.upper[i]) return false;
  return true;
}

RationalMatrix ReadUniformAlphabet(const JsonNode& node, const std::string& path, std::size_t m) {
  ExpectObject(node, path, {"step", "lower", "upper"});
  const RationalVector step = ReadVector(Require(node, path, "step"), Member(path, "step"), m);
  RequirePositive(step, Member(path, "step"));
  const RationalVector lower = ReadVector(Require(node, path, "lower"), Member(path, "lower"), m);
  const RationalVector upper = ReadVector(Require(node, path, "upper"), Member(path, "upper"), m);
  for (std::size_t i = 0; i < m; ++i) {
    if (lower[i] > upper[i])
      throw SpecError(Indexed(Member(path, "lower"), i),
                      "lower bound " + ToString(lower[i]) + " exceeds upper bound " + ToString(upper[i]));
    if (Ceil(lower[i] / step[i]) > Floor(upper[i] / step[i]))
      throw SpecError(path, "empty alphabet: no multiple of step[" + std::to_string(i) + "] = " +
                                ToString(step[i]) + " lies in [" + ToString(lower[i]) + ", " +
                                ToString(upper[i]) + "]");
  }
  RationalMatrix alphabet;
  try {
    alphabet = runtime::UniformAlphabet(step, lower, upper, kMaxAlphabet);
  } catch (const std::length_error& e) {
    throw SpecError(path, std::string(e.what()) + " exceeds the limit of " + std::to_string(kMaxAlphabet));
  }
  return alphabet;
}

RationalMatrix ReadAlphabet(const JsonNode& node, const std::string& path, std::size_t m) {
  ExpectObject(node, path, {"uniform", "values"});
  const JsonNode* uniform = node.Find("uniform");
  const JsonNode* values = node.Find("values");
  if ((uniform == nullptr) == (values == nullptr))
    throw SpecError(path, "give exactly one of \"uniform\" and \"values\"");
  if (uniform) return ReadUniformAlphabet(*uniform, Member(path, "uniform"), m);
  const std::string values_path = Member(path, "values");
  ExpectArray(*values, values_path);
  if (values->items.empty()) throw SpecError(values_path, "empty alphabet");
  if (values->items.size() > kMaxAlphabet)
    throw SpecError(values_path, "alphabet exceeds the limit of " + std::to_string(kMaxAlphabet));
  RationalMatrix alphabet;
  std::set<std::vector<std::string>> seen;
  for (std::size_t i = 0; i < values->items.size(); ++i) {
    RationalVector u = ReadVector(values->items[i], Indexed(values_path, i), m);
    std::vector<std::string> key;
    for (const Rational& x : u) key.push_back(ToString(x));
    if (!seen.insert(key).second) throw SpecError(Indexed(values_path, i), "duplicate input");
    alphabet.push_back(std::move(u));
  }
  return alphabet;
}

unsigned ReadMemory(const JsonNode& node, const std::string& path) {
  const JsonNode* memory = node.Find("memory");
  if (memory == nullptr) return 1;
  const std::string memory_path = Member(path, "memory");
  const std::optional<Rational> value = memory->kind == JsonNode::Kind::kNumber ? ParseRational(memory->text) : std::nullopt;
  if (!value || value->get_den() != 1 || *value < 1 || *value > kMaxMemory)
    throw SpecError(memory_path, "expected an integer from 1 to " + std::to_string(kMaxMemory));
  return static_cast<unsigned>(value->get_num().get_ui());
}

Objective ReadObjective(const JsonNode& node, const std::string& path) {
  ExpectObject(node, path, {"objective", "memory"});
  const JsonNode* objective = node.Find("objective");
  if (objective == nullptr) return Objective::kPracticalStability;
  const std::string objective_path = Member(path, "objective");
  if (objective->kind == JsonNode::Kind::kString) {
    for (Objective o : {Objective::kPracticalStability, Objective::kInvariance, Objective::kReach})
      if (objective->text == ObjectiveName(o)) return o;
  }
  throw SpecError(objective_path,
                  "expected one of \"practical_stability\", \"invariance\", \"reach\"");
}

// Cell and pair ids are 32-bit. (Whether the abstraction fits in memory is decided against the
// run's memory budget when it is built: memory_budget.hpp.)
void CheckSize(const Spec& spec, const CellRange& k_cells) {
  const Integer cells = k_cells.Count();
  const Integer pairs = cells * Integer(static_cast<unsigned long>(spec.inputs.size()));
  if (cells >= Integer(std::numeric_limits<std::uint32_t>::max()) ||
      pairs >= Integer(std::numeric_limits<std::uint32_t>::max()))
    throw SpecError("$.sets.K", "K has " + cells.get_str() + " cells x " + std::to_string(spec.inputs.size()) +
                                    " inputs = " + pairs.get_str() + " pairs (at least " + GiB(cells * 24 + pairs) +
                                    "), more than 2^32 - 1 cells or pairs (32-bit ids)");
}

CellRange CellsOrError(const Box& box, const Spec& spec, const std::string& path, bool inner) {
  try {
    return inner ? InnerCells(box, spec.step, spec.offset) : OuterCells(box, spec.step, spec.offset);
  } catch (const std::overflow_error& e) {
    throw SpecError(path, std::string("box too far from the grid origin: ") + e.what());
  }
}

}  // namespace

std::string_view ObjectiveName(Objective objective) {
  switch (objective) {
    case Objective::kPracticalStability: return "practical_stability";
    case Objective::kInvariance: return "invariance";
    case Objective::kReach: return "reach";
  }
  return "practical_stability";
}

Spec ParseSpec(std::string_view json_text, std::optional<unsigned> memory) {
  JsonNode root;
  try {
    root = ParseJsonTree(json_text);
  } catch (const JsonSyntaxError& e) {
    throw SpecError(e.json_path(), e.what());
  }
  const std::string path = "$";
  ExpectObject(root, path, {"qsc", "name", "system", "input", "output", "sets", "synthesis"});
  const JsonNode& version = Require(root, path, "qsc");
  // The number 1, however written (1.0, 1e0), not the string "1".
  if (version.kind != JsonNode::Kind::kNumber || ParseRational(version.text) != Rational(1))
    throw SpecError("$.qsc", "unsupported format version (expected 1)");

  Spec spec;
  if (const JsonNode* name = root.Find("name")) {
    if (name->kind != JsonNode::Kind::kString) throw SpecError("$.name", "expected a string");
    spec.name = name->text;
  }

  const std::string sys_path = "$.system";
  const JsonNode& system = ExpectObject(Require(root, path, "system"), sys_path, {"A", "B", "disturbance"});
  spec.A = ReadMatrix(Require(system, sys_path, "A"), "$.system.A", std::nullopt, std::nullopt);
  const std::size_t n = spec.A.size();
  if (spec.A.front().size() != n)
    throw SpecError("$.system.A", "expected a square matrix, found " + std::to_string(n) + " x " +
                                      std::to_string(spec.A.front().size()));
  if (n > kMaxDimension)
    throw SpecError("$.system.A", "state dimension " + std::to_string(n) + " not supported (1.." +
                                      std::to_string(kMaxDimension) + ")");
  spec.B = ReadMatrix(Require(system, sys_path, "B"), "$.system.B", n, std::nullopt);
  const std::size_t m = spec.m();
  if (const JsonNode* w = system.Find("disturbance"))
    spec.disturbance = ReadBox(*w, "$.system.disturbance", n, false);

  spec.inputs = ReadAlphabet(Require(root, path, "input"), "$.input", m);

  const JsonNode& output = ExpectObject(Require(root, path, "output"), "$.output", {"step", "offset"});
  spec.step = ReadVector(Require(output, "$.output", "step"), "$.output.step", n);
  RequirePositive(spec.step, "$.output.step");
  spec.offset = output.Find("offset") ? ReadVector(*output.Find("offset"), "$.output.offset", n)
                                      : RationalVector(n, Rational(0));

  const JsonNode& sets = ExpectObject(Require(root, path, "sets"), "$.sets", {"K", "H", "J"});
  spec.K = ReadBox(Require(sets, "$.sets", "K"), "$.sets.K", n, true);
  spec.H = ReadBox(Require(sets, "$.sets", "H"), "$.sets.H", n, true);
  spec.J = sets.Find("J") ? ReadBox(*sets.Find("J"), "$.sets.J", n, true) : spec.H;
  if (!BoxInside(spec.H, spec.K)) throw SpecError("$.sets.H", "the H box is not inside the K box");
  if (!BoxInside(spec.J, spec.K)) throw SpecError("$.sets.J", "the J box is not inside the K box");

  if (const JsonNode* synthesis = root.Find("synthesis")) {
    spec.objective = ReadObjective(*synthesis, "$.synthesis");
    spec.memory = ReadMemory(*synthesis, "$.synthesis");
  }
  spec.stated_memory = spec.memory;
  if (memory) {
    if (*memory < 1 || *memory > kMaxMemory)
      throw SpecError("$.synthesis.memory", "expected an integer from 1 to " + std::to_string(kMaxMemory));
    spec.memory = *memory;
  }

  const CellRange k_cells = CellsOrError(spec.K, spec, "$.sets.K", true);
  if (k_cells.empty()) throw SpecError("$.sets.K", "the K box contains no complete output cell");
  // With memory a window's knowledge can lie in H while no cell does (an unmeasured velocity).
  // A memory asked for explicitly is run whatever H holds (at memory 1 such a spec is unrealizable).
  if (CellsOrError(spec.H, spec, "$.sets.H", true).empty() && spec.memory == 1 && !memory)
    throw SpecError("$.sets.H", "the H box contains no complete output cell (at memory 1)");
  CellsOrError(spec.J, spec, "$.sets.J", false);
  CheckSize(spec, k_cells);
  return spec;
}

std::string ReadTextFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw UnreadableInput("cannot open " + path.string());
  std::ostringstream content;
  content << in.rdbuf();
  if (in.bad()) throw UnreadableInput("cannot read " + path.string());
  return content.str();
}

Spec ReadSpec(const std::filesystem::path& path, std::optional<unsigned> memory) {
  if (std::filesystem::is_directory(path)) throw UnreadableInput(path.string() + " is a directory");
  return ParseSpec(ReadTextFile(path), memory);
}

std::uint64_t PhysicalMemoryBytes() {
  const long pages = sysconf(_SC_PHYS_PAGES);
  const long page_size = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page_size > 0 ? static_cast<std::uint64_t>(pages) * page_size : (1ull << 34);
}

std::string GiB(const Integer& bytes) {
  std::ostringstream out;
  out.precision(3);
  out << Rational(bytes, Integer(1) << 30).get_d() << " GiB";
  return out.str();
}

}  // namespace qsc::synth
