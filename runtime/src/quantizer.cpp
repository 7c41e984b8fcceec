#include "qsc/runtime/quantizer.hpp"

#include <cmath>

namespace qsc::runtime {

Quantizer::Quantizer(std::vector<double> step, std::vector<double> offset)
    : step_(std::move(step)), offset_(std::move(offset)) {}

std::vector<std::int64_t> Quantizer::Cell(const std::vector<double>& x) const {
  std::vector<std::int64_t> cell(x.size());
  for (std::size_t i = 0; i < x.size(); ++i)
    cell[i] = static_cast<std::int64_t>(std::floor((x[i] - offset_[i]) / step_[i] + 0.5));
  return cell;
}

std::vector<double> Quantizer::Centre(const std::vector<std::int64_t>& cell) const {
  std::vector<double> centre(cell.size());
  for (std::size_t i = 0; i < cell.size(); ++i) centre[i] = offset_[i] + static_cast<double>(cell[i]) * step_[i];
  return centre;
}

}  // namespace qsc::runtime
