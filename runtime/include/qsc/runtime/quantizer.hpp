#pragma once
/// The output quantizer on real-valued states: cell k holds [o + (k − ½)Δ, o + (k + ½)Δ) per axis.

#include <cstdint>
#include <string>
#include <vector>

namespace qsc::runtime {

struct TableHeader;

class Quantizer {
 public:
  /// Decides in double precision (exact only when Δ and o are dyadic).
  Quantizer(std::vector<double> step, std::vector<double> offset);
  /// Exact: a double state is a dyadic rational, the faces are rationals from `step_exact` and
  /// `offset_exact` ("p/q"); boundary cases are decided in 128-bit integers (double precision only
  /// where a value is too large for that, far outside any grid).
  static Quantizer FromTable(const TableHeader& table);

  /// The cell index of x (rounds half up, so a lower face belongs to its cell).
  std::vector<std::int64_t> Cell(const std::vector<double>& x) const;
  /// The centre o + kΔ of a cell.
  std::vector<double> Centre(const std::vector<std::int64_t>& cell) const;

 private:
  struct ExactAxis {
    bool valid = false;
    std::int64_t step_num = 0, step_den = 1, offset_num = 0, offset_den = 1;
  };
  std::int64_t AxisCell(std::size_t axis, double x) const;

  std::vector<double> step_, offset_;
  std::vector<ExactAxis> exact_;
};

}  // namespace qsc::runtime
