#pragma once
/// Building blocks of the self-contained HTML reports (inline SVG, no scripts, no network):
/// the page, key/value tables, and the cell map of a controller table with trajectories.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "qsc/runtime/simulation/closed_loop.hpp"
#include "qsc/runtime/simulation/system.hpp"
#include "qsc/runtime/tables/table.hpp"

namespace qsc::runtime {

/// A well-formed XHTML page (also parses as XML) with a small stylesheet.
std::string HtmlPage(const std::string& title, const std::string& body);

/// `x` with `digits` significant digits (shortest form, as ostream prints it).
std::string Significant(double x, int digits);

/// A two-column table; values are escaped.
std::string HtmlTable(const std::vector<std::pair<std::string, std::string>>& rows);

/// A table with a header row and one row per entry of `rows`; cells are escaped.
std::string HtmlGrid(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows);

struct CellMapOptions {
  std::string title;
  std::size_t x_axis = 0, y_axis = 1;  // for n = 1 only x_axis is used
  /// The fixed cell indices of the other axes (a slice); empty: the cell of the origin.
  std::vector<std::int64_t> slice;
  int size = 520;
};

/// The table's cells on a plane: steps 0 (the part of H never left) green, others by worst-case
/// steps (yellow to red), unbounded purple; K, H, J outlined; trajectories projected on the plane.
std::string CellMapSvg(const LinearSystem& system, const ControllerTable& table, const CellMapOptions& options,
                       const std::vector<Trajectory>& trajectories);

}  // namespace qsc::runtime
