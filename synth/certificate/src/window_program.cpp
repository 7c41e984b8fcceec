#include "window_program.hpp"

namespace qsc::synth::meeting {

IntervalSpec::IntervalSpec(const Spec& spec) : n(spec.n()), has_w(spec.disturbance.has_value()) {
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) a.push_back(Interval::Enclose(spec.A[i][j]));
  for (const RationalVector& u : spec.inputs) {
    std::vector<Interval> shift;
    for (std::size_t i = 0; i < n; ++i) {
      Rational bu = 0;
      for (std::size_t j = 0; j < u.size(); ++j) bu += spec.B[i][j] * u[j];
      shift.push_back(Interval::Enclose(bu));
    }
    input_shift.push_back(std::move(shift));
  }
  for (std::size_t i = 0; i < n; ++i) {
    offset.push_back(Interval::Enclose(spec.offset[i]));
    step.push_back(Interval::Enclose(spec.step[i]));
    half_step.push_back(Interval::Enclose(spec.step[i] / 2));
    if (!has_w) continue;
    w_lower.push_back(Interval::Enclose(spec.disturbance->lower[i]));
    w_upper.push_back(Interval::Enclose(spec.disturbance->upper[i]));
    w_free.push_back(spec.disturbance->lower[i] < spec.disturbance->upper[i]);
  }
}

Interval IntervalSpec::Centre(std::size_t axis, std::int64_t k) const {
  return offset[axis] + Interval::Point(static_cast<double>(k)) * step[axis];
}

Interval IntervalSpec::ImageCentre(std::span<const std::int64_t> cell, std::size_t i) const {
  Interval sum = Interval::Point(0);
  for (std::size_t j = 0; j < n; ++j) sum = sum + a[i * n + j] * Centre(j, cell[j]);
  return sum;
}

WindowProgram::WindowProgram(const IntervalSpec& spec, const WindowLp& window)
    : spec_(spec), l_(window.cells.size() / spec.n) {
  const std::size_t n = spec.n;
  vars_ = n;
  w_var_.assign(l_, std::vector<std::int64_t>(n, -1));
  for (std::size_t t = 0; t < l_ && spec.has_w; ++t)
    for (std::size_t i = 0; i < n; ++i)
      if (spec.w_free[i]) w_var_[t][i] = static_cast<std::int64_t>(vars_++);
  rows_ = IntervalRows(vars_);
  last_.assign(window.cells.end() - static_cast<std::ptrdiff_t>(n), window.cells.end());
  std::vector<Form> xi(n, Form{std::vector<Interval>(vars_, Interval::Point(0)), Interval::Point(0)});
  for (std::size_t i = 0; i < n; ++i) xi[i].a[i] = Interval::Point(1);
  lower_.assign(vars_, Interval::Point(0));
  upper_.assign(vars_, Interval::Point(0));
  for (std::size_t i = 0; i < n; ++i) lower_[i] = -spec.half_step[i], upper_[i] = spec.half_step[i];
  for (std::size_t t = 0;; ++t) {
    for (std::size_t i = 0; i < n; ++i) {
      AddRow(xi[i], -1, spec.half_step[i], false);  // ξ_t,i >= −Δ_i/2
      AddRow(xi[i], 1, spec.half_step[i], true);    // ξ_t,i < Δ_i/2
    }
    if (t + 1 == l_) break;
    // ξ_{t+1} = A ξ_t + w_t + (A·centre(c_t) + B·u_t − centre(c_{t+1})).
    const auto cell = window.cells.subspan(t * n, n), next = window.cells.subspan((t + 1) * n, n);
    const std::vector<Interval>& shift = spec.input_shift[static_cast<std::size_t>(window.inputs[t])];
    std::vector<Form> following;
    for (std::size_t i = 0; i < n; ++i) {
      Form f = Step(xi, i, t);
      f.c = f.c + (shift[i] + spec.ImageCentre(cell, i) - spec.Centre(i, next[i]));
      following.push_back(std::move(f));
    }
    xi = std::move(following);
  }
  current_ = std::move(xi);
  for (std::size_t i = 0; i < n; ++i) {
    next_.push_back(Step(current_, i, l_ - 1));
    last_image_.push_back(spec.ImageCentre(last_, i));
  }
  for (std::size_t t = 0; t < l_; ++t)
    for (std::size_t i = 0; i < n; ++i) {
      if (w_var_[t][i] < 0) continue;
      const auto v = static_cast<std::size_t>(w_var_[t][i]);
      Form w{std::vector<Interval>(vars_, Interval::Point(0)), Interval::Point(0)};
      w.a[v] = Interval::Point(1);
      AddRow(w, -1, -spec.w_lower[i], false);  // w >= lower
      AddRow(w, 1, spec.w_upper[i], false);    // w <= upper
      lower_[v] = spec.w_lower[i], upper_[v] = spec.w_upper[i];
    }
  knowledge_rows_ = rows_.size();
}

void WindowProgram::AddRow(const Form& f, double sign, const Interval& bound, bool strict) {
  Interval* a = rows_.Add(bound - (sign > 0 ? f.c : -f.c), strict);
  for (std::size_t k = 0; k < vars_; ++k) a[k] = sign > 0 ? f.a[k] : -f.a[k];
}

WindowProgram::Form WindowProgram::Step(const std::vector<Form>& f, std::size_t i, std::size_t step) const {
  const std::size_t n = spec_.n;
  Form g{std::vector<Interval>(vars_, Interval::Point(0)), Interval::Point(0)};
  for (std::size_t j = 0; j < n; ++j) {
    const Interval& a = spec_.a[i * n + j];
    if (a.IsZero()) continue;
    for (std::size_t k = 0; k < vars_; ++k)
      if (!f[j].a[k].IsZero()) g.a[k] = g.a[k] + a * f[j].a[k];
    g.c = g.c + a * f[j].c;
  }
  if (spec_.has_w) {
    if (w_var_[step][i] >= 0) g.a[static_cast<std::size_t>(w_var_[step][i])] = g.a[static_cast<std::size_t>(w_var_[step][i])] + Interval::Point(1);
    else g.c = g.c + spec_.w_lower[i];
  }
  return g;
}

std::optional<bool> WindowProgram::Meets(std::size_t input, std::span<const std::int64_t> target, GuidedLp& lp) {
  const std::size_t n = spec_.n;
  rows_.Truncate(knowledge_rows_);
  // η = A ξ_l + w_l + d in [−Δ/2, Δ/2), d = A·centre(c_l) + B·u − centre(target): the rows of
  // A ξ_l + w_l with the bounds moved by d.
  for (std::size_t i = 0; i < n; ++i) {
    const Interval d = spec_.input_shift[input][i] + last_image_[i] - spec_.Centre(i, target[i]);
    AddRow(next_[i], -1, spec_.half_step[i] + d, false);
    AddRow(next_[i], 1, spec_.half_step[i] - d, true);
  }
  return lp.Feasible(rows_, lower_, upper_);
}

std::optional<bool> WindowProgram::Beyond(std::size_t axis, const Rational& bound, bool above, GuidedLp& lp) {
  rows_.Truncate(knowledge_rows_);
  const Interval centre = spec_.Centre(axis, last_[axis]), limit = Interval::Enclose(bound);
  // x = centre + ξ_l: above, −ξ < centre − bound; below, ξ < bound − centre.
  if (above) AddRow(current_[axis], -1, centre - limit, true);
  else AddRow(current_[axis], 1, limit - centre, true);
  return lp.Feasible(rows_, lower_, upper_);
}

}  // namespace qsc::synth::meeting
