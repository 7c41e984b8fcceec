#pragma once
// The JSON of what every controller table carries (spec, objective, grid, alphabet), shared by the
// memoryless and the memory table readers and writers.

#include <string>

#include <nlohmann/json.hpp>

#include "qsc/runtime/tables/table.hpp"

namespace qsc::runtime {

/// Reads spec, objective, grid and alphabet from a table's root object (TableError on a bad one).
void ParseTableHeader(const nlohmann::json& root, TableHeader& table);
/// Their members as JSON text, two-space indented, without the enclosing braces or a final comma.
std::string TableHeaderJson(const TableHeader& table);

}  // namespace qsc::runtime
