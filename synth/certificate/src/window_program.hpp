#pragma once
// A window's LPs (meeting_condition.hpp: LpWindowMeets, LpWindowBeyond) set up once per window in
// interval arithmetic that encloses their exact rows, and answered by GuidedLp: a few
// microseconds each instead of an exact LP. Nullopt where the checked answer is not confirmed;
// then the exact LP decides.

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "guided_lp.hpp"
#include "meeting_condition.hpp"

namespace qsc::synth::meeting {

/// Enclosures of the spec's numbers, made once.
struct IntervalSpec {
  explicit IntervalSpec(const Spec& spec);

  std::size_t n;
  std::vector<Interval> a;  // n × n, row-major
  std::vector<std::vector<Interval>> input_shift;  // B·u per input
  std::vector<Interval> offset, step, half_step;
  bool has_w = false;
  std::vector<Interval> w_lower, w_upper;
  std::vector<bool> w_free;  // W wider than a point on the axis (else a constant, W's lower end)

  Interval Centre(std::size_t axis, std::int64_t k) const;
  /// (A·centre(cell))_i.
  Interval ImageCentre(std::span<const std::int64_t> cell, std::size_t i) const;
};

class WindowProgram {
 public:
  WindowProgram(const IntervalSpec& spec, const WindowLp& window);

  std::optional<bool> Meets(std::size_t input, std::span<const std::int64_t> target, GuidedLp& lp);
  std::optional<bool> Beyond(std::size_t axis, const Rational& bound, bool above, GuidedLp& lp);

 private:
  // value = a·v + c over the variables v = (ξ_1, then one w per step and free axis).
  struct Form {
    std::vector<Interval> a;
    Interval c;
  };
  // sign·f <= bound (< where strict) as a row of rows_.
  void AddRow(const Form& f, double sign, const Interval& bound, bool strict);
  // Σ_j A_ij f_j + W's step `step` on axis i.
  Form Step(const std::vector<Form>& f, std::size_t i, std::size_t step) const;

  const IntervalSpec& spec_;
  std::size_t l_, vars_ = 0;
  std::vector<std::int64_t> last_;  // the current cell
  std::vector<std::vector<std::int64_t>> w_var_;  // [step][axis]: variable index, or −1
  std::vector<Form> current_;       // ξ_l
  std::vector<Form> next_;          // A ξ_l + w_l, per axis: η less its constant
  std::vector<Interval> last_image_;  // A·centre(c_l)
  IntervalRows rows_;  // the knowledge's rows, then those of the question asked
  std::size_t knowledge_rows_ = 0;
  std::vector<Interval> lower_, upper_;
};

}  // namespace qsc::synth::meeting
