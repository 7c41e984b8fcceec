#pragma once
/// The output quantizer on real-valued states: cell k holds [o + (k − ½)Δ, o + (k + ½)Δ) per axis.

#include <cstdint>
#include <string>
#include <vector>

#include "qsc/runtime/base/rational.hpp"

namespace qsc::runtime {

struct TableHeader;

class Quantizer {
 public:
  /// Decides in double precision (exact only when Δ and o are dyadic).
  Quantizer(std::vector<double> step, std::vector<double> offset);
  /// Exact for every double: a double state is a dyadic rational, the faces are the rationals of
  /// `step_exact` and `offset_exact`; decided in 128-bit integers, or in GMP rationals where those
  /// would overflow (huge or subnormal states, large numerators). Without exact texts, as above.
  static Quantizer FromTable(const TableHeader& table);

  /// The cell index of x (rounds half up, so a lower face belongs to its cell); saturated to
  /// the int64 range far outside any grid (±inf too; NaN gives the lowest index).
  std::vector<std::int64_t> Cell(const std::vector<double>& x) const;
  /// The centre o + kΔ of a cell.
  std::vector<double> Centre(const std::vector<std::int64_t>& cell) const;

 private:
  struct ExactAxis {
    bool valid = false;
    bool small = false;  // the fractions below hold step and offset (else only the rationals)
    std::int64_t step_num = 0, step_den = 1, offset_num = 0, offset_den = 1;
    Rational step, offset;
  };
  std::int64_t AxisCell(std::size_t axis, double x) const;

  std::vector<double> step_, offset_;
  std::vector<ExactAxis> exact_;
};

/// ⌊(x − o)/Δ + ½⌋ exactly, saturated to the int64 range: the cell of x on one axis.
std::int64_t ExactAxisCell(const Rational& x, const Rational& step, const Rational& offset);

}  // namespace qsc::runtime
