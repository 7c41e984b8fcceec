#include "qsc/runtime/tables/table.hpp"

#include "table_header.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "qsc/runtime/base/rational.hpp"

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
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) text += ", ";
    text += format(values[i]);
  }
  text += ']';
  return text;
}

std::string Quoted(const std::string& s) { return json(s).dump(); }

// `values` must have `length` entries, each the nearest double of the rational in `exact`.
void CheckExactPairs(const std::vector<double>& values, const std::vector<std::string>& exact, std::size_t length,
                     const std::string& path, const std::string& exact_path, bool positive) {
  if (values.size() != length || exact.size() != length)
    throw TableError(path + ": expected " + std::to_string(length) + " values and as many in " + exact_path);
  for (std::size_t i = 0; i < length; ++i) {
    const std::string at = '[' + std::to_string(i) + ']';
    const std::optional<Rational> value = ParseRational(exact[i]);
    if (!value) throw TableError("$." + exact_path + at + ": " + Quoted(exact[i]) + " is not an exact number");
    if (positive && *value <= 0) throw TableError("$." + exact_path + at + ": must be positive, found " + exact[i]);
    if (values[i] != NearestDouble(*value))  // −0 passes for 0
      throw TableError(path + at + ": " + Number(values[i]) + " is not the nearest double of its exact value " + exact[i] +
                       " (" + exact_path + at + ")");
  }
}

}  // namespace

std::uint64_t CellBox::Id(std::span<const std::int64_t> cell) const {
  std::uint64_t id = 0;
  for (std::size_t i = 0; i < cell.size(); ++i) id = id * extent(i) + static_cast<std::uint64_t>(cell[i] - lower[i]);
  return id;
}

bool CellBox::Contains(std::span<const std::int64_t> cell) const {
  for (std::size_t i = 0; i < cell.size(); ++i)
    if (cell[i] < lower[i] || cell[i] > upper[i]) return false;
  return cells != 0;
}

TableEntry ControllerTable::entry(std::size_t i) const {
  const auto c = cell(i);
  return TableEntry{std::vector<std::int64_t>(c.begin(), c.end()), input(i), steps(i)};
}

void ControllerTable::Add(std::span<const std::int64_t> cell, std::int32_t input, std::optional<std::uint32_t> steps) {
  if (cell.size() != step.size())
    throw std::invalid_argument("ControllerTable::Add: cell of dimension " + std::to_string(cell.size()) +
                                ", the grid has " + std::to_string(step.size()));
  if (steps == kNoBound) throw std::invalid_argument("ControllerTable::Add: step count too large");
  cells_.insert(cells_.end(), cell.begin(), cell.end());
  inputs_of_.push_back(input);
  steps_.push_back(steps.value_or(kNoBound));
}

void ControllerTable::Reserve(std::size_t entries) {
  cells_.reserve(entries * step.size());
  inputs_of_.reserve(entries);
  steps_.reserve(entries);
}

bool ControllerTable::SortCells() {
  std::vector<std::size_t> order(size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  auto less = [&](std::size_t a, std::size_t b) {
    const auto x = cell(a), y = cell(b);
    return std::lexicographical_compare(x.begin(), x.end(), y.begin(), y.end());
  };
  if (std::is_sorted(order.begin(), order.end(), less)) {
    for (std::size_t i = 1; i < size(); ++i)
      if (std::ranges::equal(cell(i), cell(i - 1))) return false;
    return true;
  }
  std::sort(order.begin(), order.end(), less);
  for (std::size_t i = 1; i < order.size(); ++i)
    if (std::ranges::equal(cell(order[i]), cell(order[i - 1]))) return false;
  ControllerTable sorted;
  sorted.step = step;
  sorted.Reserve(size());
  for (std::size_t i : order) sorted.Add(cell(i), input(i), steps(i));
  cells_ = std::move(sorted.cells_);
  inputs_of_ = std::move(sorted.inputs_of_);
  steps_ = std::move(sorted.steps_);
  return true;
}

CellBox BoundsOf(std::span<const std::int64_t> cells, std::size_t n) {
  CellBox box{std::vector<std::int64_t>(n, 0), std::vector<std::int64_t>(n, -1), 0};
  if (cells.empty()) return box;
  box.lower.assign(cells.begin(), cells.begin() + static_cast<std::ptrdiff_t>(n));
  box.upper = box.lower;
  for (std::size_t at = 0; at < cells.size(); at += n)
    for (std::size_t i = 0; i < n; ++i) {
      box.lower[i] = std::min(box.lower[i], cells[at + i]);
      box.upper[i] = std::max(box.upper[i], cells[at + i]);
    }
  // Saturating: cells spread over the whole int64 range must not wrap the count.
  unsigned __int128 count = 1;
  constexpr unsigned __int128 kMax = std::numeric_limits<std::uint64_t>::max();
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned __int128 extent =
        static_cast<unsigned __int128>(static_cast<std::uint64_t>(box.upper[i]) - static_cast<std::uint64_t>(box.lower[i])) + 1;
    count = std::min(count * extent, kMax);
  }
  box.cells = static_cast<std::uint64_t>(count);
  return box;
}

CellBox ControllerTable::Bounds() const { return BoundsOf(cells_, step.size()); }

std::size_t ControllerTable::Find(std::span<const std::int64_t> target) const {
  if (target.size() != step.size()) return kNotFound;
  std::size_t lo = 0, hi = size();
  while (lo < hi) {  // first entry not below target
    const std::size_t mid = lo + (hi - lo) / 2;
    const auto c = cell(mid);
    if (std::lexicographical_compare(c.begin(), c.end(), target.begin(), target.end()))
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo < size() && std::ranges::equal(cell(lo), target) ? lo : kNotFound;
}

void CheckExactFields(const TableHeader& table) {
  const std::size_t n = table.step.size();
  CheckExactPairs(table.step, table.step_exact, n, "$.grid.step", "grid.step_exact", true);
  CheckExactPairs(table.offset, table.offset_exact, n, "$.grid.offset", "grid.offset_exact", false);
  if (table.inputs.size() != table.inputs_exact.size())
    throw TableError("$.inputs: " + std::to_string(table.inputs.size()) + " inputs but " +
                     std::to_string(table.inputs_exact.size()) + " in inputs_exact");
  const std::size_t m = table.inputs.empty() ? 0 : table.inputs[0].size();
  for (std::size_t u = 0; u < table.inputs.size(); ++u) {
    const std::string at = '[' + std::to_string(u) + ']';
    CheckExactPairs(table.inputs[u], table.inputs_exact[u], m, "$.inputs" + at, "inputs_exact" + at, false);
  }
}

void ParseTableHeader(const json& root, TableHeader& table) {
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
    const std::string at = '[' + std::to_string(i) + ']';  // not "[" + …: GCC 12 -Wrestrict false positive
    table.inputs.push_back(Doubles(inputs[i], "$.inputs" + at, m));
    table.inputs_exact.push_back(Strings(inputs_exact[i], "$.inputs_exact" + at, m));
  }
}

std::string TableHeaderJson(const TableHeader& table) {
  auto number = [](double x) { return Number(x); };
  std::string text = "  \"spec\": " + Quoted(table.spec_name) +
                     ",\n  \"objective\": " + Quoted(table.objective) + ",\n  \"grid\": {\"step\": " +
                     JoinArray(table.step, number) + ", \"offset\": " + JoinArray(table.offset, number) +
                     ", \"step_exact\": " + JoinArray(table.step_exact, Quoted) +
                     ", \"offset_exact\": " + JoinArray(table.offset_exact, Quoted) + "},\n  \"inputs\": [";
  for (std::size_t i = 0; i < table.inputs.size(); ++i) {
    if (i) text += ", ";
    text += JoinArray(table.inputs[i], number);
  }
  text += "],\n  \"inputs_exact\": [";
  for (std::size_t i = 0; i < table.inputs_exact.size(); ++i) {
    if (i) text += ", ";
    text += JoinArray(table.inputs_exact[i], Quoted);
  }
  text += "]";
  return text;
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
    ParseTableHeader(root, table);
    const std::size_t n = table.step.size();
    const json& cells = Field(root, "$", "cells");
    if (!cells.is_array()) throw TableError("$.cells: expected an array");
    table.Reserve(cells.size());
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const std::string at = "$.cells[" + std::to_string(i) + "]";
      const json& cell = Field(cells[i], at, "cell");
      const json& input = Field(cells[i], at, "input");
      TableEntry entry;
      if (!cell.is_array() || cell.size() != n) throw TableError(at + ".cell: expected " + std::to_string(n) + " integers");
      for (const json& k : cell) {
        if (!k.is_number_integer() || (k.is_number_unsigned() && k.get<std::uint64_t>() > INT64_MAX))
          throw TableError(at + ".cell: expected integers of 64 bits");
        entry.cell.push_back(k.get<std::int64_t>());
      }
      if (!input.is_number_integer() || (input.is_number_unsigned() && input.get<std::uint64_t>() > INT64_MAX) ||
          input.get<std::int64_t>() < -1 ||
          input.get<std::int64_t>() >= static_cast<std::int64_t>(table.inputs.size()))
        throw TableError(at + ".input: expected an index into inputs, or -1");
      entry.input = input.get<std::int32_t>();
      if (cells[i].contains("steps") && !cells[i]["steps"].is_null()) {
        const json& steps = cells[i]["steps"];
        if (!steps.is_number_unsigned() || steps.get<std::uint64_t>() >= 0xFFFFFFFFu)
          throw TableError(at + ".steps: expected a non-negative integer below 2^32 - 1, or null");
        entry.steps = steps.get<std::uint32_t>();
      }
      table.Add(entry);
    }
  } catch (const json::exception& e) {
    throw TableError(std::string("$: ") + e.what());
  }
  if (!table.SortCells()) throw TableError("$.cells: duplicate cell");
  CheckExactFields(table);
  return table;
}

void WriteControllerJson(const ControllerTable& table, const std::function<void(std::string_view)>& write) {
  std::string text = "{\n  \"qsc_controller\": 1,\n" + TableHeaderJson(table);
  text += ",\n  \"cells\": [";
  // Tables reach millions of lines: appended in place, handed on a megabyte at a time.
  constexpr std::size_t kPiece = 1 << 20;
  text.reserve(kPiece + 4096);
  char digits[24];
  auto integer = [&](auto value) {
    text.append(digits, static_cast<std::size_t>(std::to_chars(digits, digits + sizeof digits, value).ptr - digits));
  };
  for (std::size_t i = 0; i < table.size(); ++i) {
    const auto cell = table.cell(i);
    text += i ? ",\n    {\"cell\": [" : "\n    {\"cell\": [";
    for (std::size_t k = 0; k < cell.size(); ++k) {
      if (k) text += ", ";
      integer(cell[k]);
    }
    text += "], \"input\": ";
    integer(table.input(i));
    text += ", \"steps\": ";
    if (const auto steps = table.steps(i))
      integer(*steps);
    else
      text += "null";
    text += '}';
    if (text.size() >= kPiece) {
      write(text);
      text.clear();
    }
  }
  text += "\n  ]\n}\n";
  write(text);
}

std::string ControllerJson(const ControllerTable& table) {
  std::string text;
  WriteControllerJson(table, [&](std::string_view piece) { text += piece; });
  return text;
}

}  // namespace qsc::runtime
