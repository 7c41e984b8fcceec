#pragma once
/// The output quantizer on real-valued states: cell k holds [o + (k − ½)Δ, o + (k + ½)Δ) per axis.

#include <cstdint>
#include <vector>

namespace qsc::runtime {

class Quantizer {
 public:
  Quantizer(std::vector<double> step, std::vector<double> offset);

  /// The cell index of x (rounds half up, so a lower face belongs to its cell).
  std::vector<std::int64_t> Cell(const std::vector<double>& x) const;
  /// The centre o + kΔ of a cell.
  std::vector<double> Centre(const std::vector<std::int64_t>& cell) const;

 private:
  std::vector<double> step_, offset_;
};

}  // namespace qsc::runtime
