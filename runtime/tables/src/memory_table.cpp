#include "qsc/runtime/tables/memory_table.hpp"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <sstream>
#include <tuple>

#include "memory_table_checks.hpp"
#include "qsc/runtime/tables/memory_table_binary.hpp"
#include "qsc/runtime/tables/table_binary.hpp"
#include "qsct_format.hpp"
#include "table_header.hpp"

namespace qsc::runtime {
namespace {

using nlohmann::json;

json ParseRoot(const std::string& text) {
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    throw TableError(std::string("$: malformed JSON: ") + e.what());
  }
}

std::vector<std::int64_t> CellOf(const json& node, const std::string& path, std::size_t n) {
  if (!node.is_array() || node.size() != n) throw TableError(path + ": expected a cell of " + std::to_string(n) + " integers");
  std::vector<std::int64_t> cell;
  for (const json& k : node) {
    if (!k.is_number_integer() || (k.is_number_unsigned() && k.get<std::uint64_t>() > INT64_MAX))
      throw TableError(path + ": expected integers of 64 bits");
    cell.push_back(k.get<std::int64_t>());
  }
  return cell;
}

std::int32_t InputIndex(const json& node, const std::string& path, std::size_t inputs, bool none_allowed) {
  if (!node.is_number_integer() || (node.is_number_unsigned() && node.get<std::uint64_t>() > INT64_MAX) ||
      node.get<std::int64_t>() < (none_allowed ? -1 : 0) ||
      node.get<std::int64_t>() >= static_cast<std::int64_t>(inputs))
    throw TableError(path + ": expected an index into inputs" + (none_allowed ? ", or -1" : ""));
  return node.get<std::int32_t>();
}

void AppendCell(std::string& text, std::span<const std::int64_t> cell) {
  char digits[24];
  text += '[';
  for (std::size_t k = 0; k < cell.size(); ++k) {
    if (k) text += ", ";
    text.append(digits, static_cast<std::size_t>(std::to_chars(digits, digits + sizeof digits, cell[k]).ptr - digits));
  }
  text += ']';
}

}  // namespace

bool MemoryTable::Index() {
  start_.clear();
  const std::size_t n = step.size();
  for (std::uint32_t v = 0; v < nodes.size(); ++v)
    if (nodes[v].cells.size() == n && !start_.try_emplace(nodes[v].cells, v).second) return false;
  return true;
}

std::uint32_t MemoryTable::Start(std::span<const std::int64_t> cell) const {
  const auto it = start_.find(std::vector<std::int64_t>(cell.begin(), cell.end()));
  return it == start_.end() ? kNone : it->second;
}

std::uint32_t MemoryTable::Next(std::uint32_t node, std::span<const std::int64_t> cell) const {
  const auto& next = nodes[node].next;
  const auto it = std::lower_bound(next.begin(), next.end(), cell, [](const auto& entry, std::span<const std::int64_t> c) {
    return std::lexicographical_compare(entry.first.begin(), entry.first.end(), c.begin(), c.end());
  });
  return it != next.end() && std::ranges::equal(it->first, cell) ? it->second : kNone;
}

void CheckWindowsAndIndex(MemoryTable& table, const std::string& where) {
  std::vector<std::uint32_t> order(table.nodes.size());
  for (std::uint32_t v = 0; v < order.size(); ++v) order[v] = v;
  auto window = [&](std::uint32_t v) { return std::tie(table.nodes[v].cells, table.nodes[v].inputs); };
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return window(a) < window(b); });
  for (std::size_t k = 1; k < order.size(); ++k) {
    if (window(order[k - 1]) != window(order[k])) continue;
    const std::string nodes = " (nodes " + std::to_string(order[k - 1]) + " and " + std::to_string(order[k]) + ")";
    throw TableError(where + (table.nodes[order[k]].inputs.empty() ? ": two start nodes for one cell" : ": two nodes for one window") + nodes);
  }
  table.Index();  // true: the start nodes' windows are distinct
  CheckExactFields(table);
}

unsigned ControllerMemory(const std::string& text) {
  const json root = ParseRoot(text);
  if (!root.is_object() || !root.contains("memory")) return 1;
  const json& memory = root["memory"];
  if (!memory.is_number_unsigned() || memory.get<std::uint64_t>() < 1 || memory.get<std::uint64_t>() > kMaxMemory)
    throw TableError("$.memory: expected an integer from 1 to " + std::to_string(kMaxMemory));
  return memory.get<unsigned>();
}

MemoryTable ParseMemoryControllerJson(const std::string& text) {
  const json root = ParseRoot(text);
  if (!root.is_object() || !root.contains("qsc_controller") || root["qsc_controller"] != 1)
    throw TableError("$.qsc_controller: not a qsc controller table (format 1)");
  MemoryTable table;
  try {
    table.memory = ControllerMemory(text);
    ParseTableHeader(root, table);
    const std::size_t n = table.step.size(), inputs = table.inputs.size();
    const json& nodes = root.contains("nodes") ? root["nodes"] : json();
    if (!nodes.is_array()) throw TableError("$.nodes: expected an array");
    for (std::size_t v = 0; v < nodes.size(); ++v) {
      const std::string at = "$.nodes[" + std::to_string(v) + "]";
      if (!nodes[v].is_object()) throw TableError(at + ": expected an object");
      MemoryNode node;
      const json& window = nodes[v].contains("window") ? nodes[v]["window"] : json();
      if (!window.is_array() || window.size() % 2 == 0 || window.size() > 2 * table.memory - 1)
        throw TableError(at + ".window: expected cell, input, cell, ... with at most " + std::to_string(table.memory) +
                         " cells");
      for (std::size_t k = 0; k < window.size(); ++k) {
        const std::string item = at + ".window[" + std::to_string(k) + "]";
        if (k % 2 == 0) {
          const std::vector<std::int64_t> cell = CellOf(window[k], item, n);
          node.cells.insert(node.cells.end(), cell.begin(), cell.end());
        } else {
          node.inputs.push_back(InputIndex(window[k], item, inputs, false));
        }
      }
      node.input = InputIndex(nodes[v].contains("input") ? nodes[v]["input"] : json(), at + ".input", inputs, true);
      if (nodes[v].contains("steps") && !nodes[v]["steps"].is_null()) {
        const json& steps = nodes[v]["steps"];
        if (!steps.is_number_unsigned() || steps.get<std::uint64_t>() >= 0xFFFFFFFFu)
          throw TableError(at + ".steps: expected a non-negative integer below 2^32 - 1, or null");
        node.steps = steps.get<std::uint32_t>();
      }
      const json& next = nodes[v].contains("next") ? nodes[v]["next"] : json::array();
      if (!next.is_array()) throw TableError(at + ".next: expected an array of [cell, node] pairs");
      for (std::size_t k = 0; k < next.size(); ++k) {
        const std::string item = at + ".next[" + std::to_string(k) + "]";
        if (!next[k].is_array() || next[k].size() != 2 || !next[k][1].is_number_unsigned() ||
            next[k][1].get<std::uint64_t>() >= nodes.size())
          throw TableError(item + ": expected [cell, node] with a node index below " + std::to_string(nodes.size()));
        node.next.emplace_back(CellOf(next[k][0], item + "[0]", n), next[k][1].get<std::uint32_t>());
      }
      if (!std::is_sorted(node.next.begin(), node.next.end()) ||
          std::adjacent_find(node.next.begin(), node.next.end(),
                             [](const auto& a, const auto& b) { return a.first == b.first; }) != node.next.end())
        throw TableError(at + ".next: cells must be sorted and distinct");
      table.nodes.push_back(std::move(node));
    }
  } catch (const json::exception& e) {
    throw TableError(std::string("$: ") + e.what());
  }
  CheckWindowsAndIndex(table, "$.nodes");
  return table;
}

std::string MemoryControllerJson(const MemoryTable& table) {
  const std::size_t n = table.step.size();
  std::string text = "{\n  \"qsc_controller\": 1,\n  \"memory\": " + std::to_string(table.memory) + ",\n" +
                     TableHeaderJson(table) + ",\n  \"nodes\": [";
  for (std::size_t v = 0; v < table.nodes.size(); ++v) {
    const MemoryNode& node = table.nodes[v];
    text += v ? ",\n    {\"window\": [" : "\n    {\"window\": [";
    for (std::size_t k = 0; k * n < node.cells.size(); ++k) {
      if (k) text += ", " + std::to_string(node.inputs[k - 1]) + ", ";
      AppendCell(text, std::span<const std::int64_t>(node.cells).subspan(k * n, n));
    }
    text += "], \"input\": " + std::to_string(node.input) + ", \"steps\": " +
            (node.steps ? std::to_string(*node.steps) : std::string("null")) + ", \"next\": [";
    for (std::size_t k = 0; k < node.next.size(); ++k) {
      if (k) text += ", ";
      text += '[';
      AppendCell(text, node.next[k].first);
      text += ", " + std::to_string(node.next[k].second) + ']';
    }
    text += "]}";
  }
  text += "\n  ]\n}\n";
  return text;
}

std::variant<ControllerTable, MemoryTable> ReadAnyController(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in || std::filesystem::is_directory(path)) throw TableUnreadable("cannot open " + path.string());
  std::ostringstream content;
  content << in.rdbuf();
  const std::string bytes = content.str();
  if (qsct::Version(bytes) == qsct::kMemoryVersion) return ParseMemoryControllerBinary(bytes);
  if (bytes.rfind("QSCT", 0) == 0) return ParseControllerBinary(bytes);
  // Without the key (as text) the table is memoryless: no second parse of a large table.
  if (bytes.find("\"memory\"") != std::string::npos && ControllerMemory(bytes) > 1)
    return ParseMemoryControllerJson(bytes);
  return ParseControllerJson(bytes);
}

}  // namespace qsc::runtime
