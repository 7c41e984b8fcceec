#include "qsc/runtime/table.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace qsc::runtime {
namespace {

using nlohmann::json;

const json& Field(const json& object, const std::string& path, const char* key) {
  if (!object.is_object()) throw TableError(path + ": expected an object");
  auto it = object.find(key);
  if (it == object.end()) throw TableError(path + "." + key + ": missing required key");
  return *it;
}

std::vector<double> Doubles(const json& array, const std::string& path, std::size_t length) {
  if (!array.is_array() || array.size() != length)
    throw TableError(path + ": expected an array of " + std::to_string(length) + " numbers");
  std::vector<double> values;
  for (std::size_t i = 0; i < length; ++i) {
    if (!array[i].is_number()) throw TableError(path + "[" + std::to_string(i) + "]: expected a number");
    values.push_back(array[i].get<double>());
  }
  return values;
}

std::vector<std::string> Strings(const json& array, const std::string& path, std::size_t length) {
  if (!array.is_array() || array.size() != length)
    throw TableError(path + ": expected an array of " + std::to_string(length) + " strings");
  std::vector<std::string> values;
  for (std::size_t i = 0; i < length; ++i) {
    if (!array[i].is_string()) throw TableError(path + "[" + std::to_string(i) + "]: expected a string");
    values.push_back(array[i].get<std::string>());
  }
  return values;
}

std::string Number(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

template <class T, class F>
std::string JoinArray(const std::vector<T>& values, F format) {
  std::string text = "[";
  for (std::size_t i = 0; i < values.size(); ++i) text += (i ? ", " : "") + format(values[i]);
  return text + "]";
}

std::string Quoted(const std::string& s) { return json(s).dump(); }

}  // namespace

std::uint64_t CellBox::Id(const std::vector<std::int64_t>& cell) const {
  std::uint64_t id = 0;
  for (std::size_t i = 0; i < cell.size(); ++i) id = id * extent(i) + static_cast<std::uint64_t>(cell[i] - lower[i]);
  return id;
}

CellBox ControllerTable::Bounds() const {
  const std::size_t n = step.size();
  CellBox box{std::vector<std::int64_t>(n, 0), std::vector<std::int64_t>(n, -1), 0};
  if (entries.empty()) return box;
  box.lower = box.upper = entries.front().cell;
  for (const TableEntry& e : entries)
    for (std::size_t i = 0; i < n; ++i) {
      box.lower[i] = std::min(box.lower[i], e.cell[i]);
      box.upper[i] = std::max(box.upper[i], e.cell[i]);
    }
  box.cells = 1;
  for (std::size_t i = 0; i < n; ++i) box.cells *= static_cast<std::uint64_t>(box.upper[i] - box.lower[i] + 1);
  return box;
}

const TableEntry* ControllerTable::Lookup(const std::vector<std::int64_t>& cell) const {
  auto it = std::lower_bound(entries.begin(), entries.end(), cell,
                             [](const TableEntry& e, const std::vector<std::int64_t>& c) { return e.cell < c; });
  return it != entries.end() && it->cell == cell ? &*it : nullptr;
}

ControllerTable ParseControllerJson(const std::string& text) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::exception& e) {
    throw TableError(std::string("$: malformed JSON: ") + e.what());
  }
  if (!root.is_object() || !root.contains("qsc_controller") || root["qsc_controller"] != 1)
    throw TableError("$.qsc_controller: not a qsc controller table (format 1)");
  ControllerTable table;
  try {
    if (root.contains("spec") && root["spec"].is_string()) table.spec_name = root["spec"];
    if (root.contains("objective") && root["objective"].is_string()) table.objective = root["objective"];
    const json& grid = Field(root, "$", "grid");
    const json& step = Field(grid, "$.grid", "step");
    if (!step.is_array() || step.empty()) throw TableError("$.grid.step: expected a non-empty array");
    const std::size_t n = step.size();
    table.step = Doubles(step, "$.grid.step", n);
    table.offset = Doubles(Field(grid, "$.grid", "offset"), "$.grid.offset", n);
    for (std::size_t i = 0; i < n; ++i)
      if (!(table.step[i] > 0) || !std::isfinite(table.step[i]) || !std::isfinite(table.offset[i]))
        throw TableError("$.grid.step[" + std::to_string(i) + "]: must be positive and finite");
    table.step_exact = Strings(Field(grid, "$.grid", "step_exact"), "$.grid.step_exact", n);
    table.offset_exact = Strings(Field(grid, "$.grid", "offset_exact"), "$.grid.offset_exact", n);
    const json& inputs = Field(root, "$", "inputs");
    const json& inputs_exact = Field(root, "$", "inputs_exact");
    if (!inputs.is_array() || inputs.empty() || !inputs_exact.is_array() || inputs_exact.size() != inputs.size())
      throw TableError("$.inputs: expected non-empty arrays inputs and inputs_exact of equal length");
    const std::size_t m = inputs[0].is_array() ? inputs[0].size() : 0;
    for (std::size_t i = 0; i < inputs.size(); ++i) {
      const std::string at = "[" + std::to_string(i) + "]";
      table.inputs.push_back(Doubles(inputs[i], "$.inputs" + at, m));
      table.inputs_exact.push_back(Strings(inputs_exact[i], "$.inputs_exact" + at, m));
    }
    const json& cells = Field(root, "$", "cells");
    if (!cells.is_array()) throw TableError("$.cells: expected an array");
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const std::string at = "$.cells[" + std::to_string(i) + "]";
      const json& cell = Field(cells[i], at, "cell");
      const json& input = Field(cells[i], at, "input");
      TableEntry entry;
      if (!cell.is_array() || cell.size() != n) throw TableError(at + ".cell: expected " + std::to_string(n) + " integers");
      for (const json& k : cell) {
        if (!k.is_number_integer()) throw TableError(at + ".cell: expected integers");
        entry.cell.push_back(k.get<std::int64_t>());
      }
      if (!input.is_number_integer() || input.get<std::int64_t>() < -1 ||
          input.get<std::int64_t>() >= static_cast<std::int64_t>(table.inputs.size()))
        throw TableError(at + ".input: expected an index into inputs, or -1");
      entry.input = input.get<std::int32_t>();
      if (cells[i].contains("steps") && !cells[i]["steps"].is_null()) {
        const json& steps = cells[i]["steps"];
        if (!steps.is_number_unsigned()) throw TableError(at + ".steps: expected a non-negative integer or null");
        entry.steps = steps.get<std::uint32_t>();
      }
      table.entries.push_back(std::move(entry));
    }
  } catch (const json::exception& e) {
    throw TableError(std::string("$: ") + e.what());
  }
  std::sort(table.entries.begin(), table.entries.end(),
            [](const TableEntry& a, const TableEntry& b) { return a.cell < b.cell; });
  for (std::size_t i = 1; i < table.entries.size(); ++i)
    if (table.entries[i].cell == table.entries[i - 1].cell) throw TableError("$.cells: duplicate cell");
  return table;
}

std::string ControllerJson(const ControllerTable& table) {
  auto number = [](double x) { return Number(x); };
  std::string text = "{\n  \"qsc_controller\": 1,\n  \"spec\": " + Quoted(table.spec_name) +
                     ",\n  \"objective\": " + Quoted(table.objective) + ",\n  \"grid\": {\"step\": " +
                     JoinArray(table.step, number) + ", \"offset\": " + JoinArray(table.offset, number) +
                     ", \"step_exact\": " + JoinArray(table.step_exact, Quoted) +
                     ", \"offset_exact\": " + JoinArray(table.offset_exact, Quoted) + "},\n  \"inputs\": [";
  for (std::size_t i = 0; i < table.inputs.size(); ++i)
    text += (i ? ", " : "") + JoinArray(table.inputs[i], number);
  text += "],\n  \"inputs_exact\": [";
  for (std::size_t i = 0; i < table.inputs_exact.size(); ++i)
    text += (i ? ", " : "") + JoinArray(table.inputs_exact[i], Quoted);
  text += "],\n  \"cells\": [";
  // Tables reach millions of lines: append in place, no temporaries per entry.
  text.reserve(text.size() + table.entries.size() * (40 + 8 * table.step.size()));
  char digits[24];
  auto integer = [&](auto value) {
    text.append(digits, static_cast<std::size_t>(std::to_chars(digits, digits + sizeof digits, value).ptr - digits));
  };
  for (std::size_t i = 0; i < table.entries.size(); ++i) {
    const TableEntry& e = table.entries[i];
    text += i ? ",\n    {\"cell\": [" : "\n    {\"cell\": [";
    for (std::size_t k = 0; k < e.cell.size(); ++k) {
      if (k) text += ", ";
      integer(e.cell[k]);
    }
    text += "], \"input\": ";
    integer(e.input);
    text += ", \"steps\": ";
    if (e.steps)
      integer(*e.steps);
    else
      text += "null";
    text += '}';
  }
  text += "\n  ]\n}\n";
  return text;
}

}  // namespace qsc::runtime
