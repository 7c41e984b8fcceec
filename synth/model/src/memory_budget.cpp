#include "qsc/synth/model/memory_budget.hpp"

#include <cctype>
#include <cmath>
#include <stdexcept>


namespace qsc::synth {
namespace {

// The program itself, its libraries and buffers: 8 to 9 MiB resident on the smallest specs.
const Integer kFixedBytes = Integer(12) << 20;

}  // namespace

std::uint64_t DefaultMemoryBudget() { return PhysicalMemoryBytes() / 4 * 3; }

std::uint64_t ParseByteCount(std::string_view text) {
  const std::string original(text);
  int shift = 0;
  if (!text.empty()) {
    switch (std::toupper(static_cast<unsigned char>(text.back()))) {
      case 'K': shift = 10; break;
      case 'M': shift = 20; break;
      case 'G': shift = 30; break;
      case 'T': shift = 40; break;
      default: break;
    }
    if (shift != 0) text.remove_suffix(1);
  }
  const bool plain = !text.empty() && text.find_first_not_of("0123456789.") == std::string_view::npos &&
                     text.find('.') == text.rfind('.') && text.front() != '.' && text.back() != '.';
  if (!plain) throw std::invalid_argument("not a size (e.g. 8G, 512M, 1000000): " + original);
  const double value = std::stod(std::string(text)) * std::ldexp(1.0, shift);
  if (!(value >= 1) || value >= 0x1p63) throw std::invalid_argument("size out of range: " + original);
  return static_cast<std::uint64_t>(value);
}

Integer PatternedSynthesisBytes(std::uint64_t cells, std::uint64_t inputs) {
  const Integer c(std::to_string(cells));
  return c * Integer(std::to_string(inputs)) + c * 24 + kFixedBytes;
}

Integer ExplicitSynthesisBytes(std::uint64_t cells, std::uint64_t inputs, const Integer& transitions) {
  const Integer pairs = Integer(std::to_string(cells)) * Integer(std::to_string(inputs));
  return PatternedSynthesisBytes(cells, inputs) + transitions * 4 + pairs * 9;
}

Integer WindowSynthesisBytes(std::uint64_t nodes, std::uint64_t transitions) {
  return Integer(std::to_string(nodes)) * 200 + Integer(std::to_string(transitions)) * 40 + kFixedBytes;
}

void CheckMemoryBudget(const std::string& path, const Integer& estimate, std::uint64_t budget, const std::string& what) {
  const bool chosen = budget != 0;
  if (!chosen) budget = DefaultMemoryBudget();
  if (estimate <= Integer(std::to_string(budget))) return;
  throw BudgetExceeded(path, what + " needs about " + GiB(estimate) + ", more than the memory budget of " +
                            GiB(Integer(std::to_string(budget))) +
                            (chosen ? " (--max-memory)"
                                    : " (75 % of this machine's " + GiB(Integer(std::to_string(PhysicalMemoryBytes()))) +
                                          "; --max-memory SIZE changes it)"));
}

}  // namespace qsc::synth
