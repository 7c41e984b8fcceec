#include "planar_filter.hpp"

#include <algorithm>
#include <cmath>

namespace qsc::synth {
namespace {

constexpr double kModerate = 0x1p100;  // spec numbers below this cannot overflow a double here
constexpr double kCellLimit = 0x1p50;  // cell indices below this are exact doubles, also ± ½

bool Moderate(Interval x) { return std::isfinite(x.lo) && std::isfinite(x.hi) && std::fabs(x.lo) < kModerate && std::fabs(x.hi) < kModerate; }

// floor(q) when every value of q has the same floor and none is an integer (else none).
std::optional<std::int64_t> DecidedFloor(Interval q) {
  const double f = std::floor(q.lo);
  if (!(q.lo > f && q.hi < f + 1 && std::fabs(f) < kCellLimit)) return std::nullopt;
  return static_cast<std::int64_t>(f);
}

Interval Dot(const IntervalPoint& a, const IntervalPoint& b) { return a[0] * b[0] + a[1] * b[1]; }

// The least of ν·y over the box [lower, upper] (closed), per axis at the end ν's sign picks.
Interval BoxMinimum(const IntervalPoint& normal, const IntervalPoint& lower, const IntervalPoint& upper) {
  Interval sum{0, 0};
  for (std::size_t i = 0; i < 2; ++i) {
    const Interval at_lower = normal[i] * lower[i], at_upper = normal[i] * upper[i];
    sum = sum + (normal[i].lo >= 0 ? at_lower : normal[i].hi <= 0 ? at_upper : Min(at_lower, at_upper));
  }
  return sum;
}

}  // namespace

std::optional<PlanarFilter> PlanarFilter::For(const Spec& spec, const CellRange& k, const std::vector<RationalVector>& input_shift) {
  if (spec.n() != 2) return std::nullopt;
  PlanarFilter f;
  bool moderate = true;
  auto enclose = [&](const Rational& x) {
    const Interval e = Interval::Enclose(x);
    moderate = moderate && Moderate(e);
    return e;
  };
  for (std::size_t i = 0; i < 2; ++i) {
    for (std::size_t j = 0; j < 2; ++j) f.a_[i][j] = enclose(spec.A[i][j]);
    f.offset_[i] = enclose(spec.offset[i]);
    f.step_[i] = enclose(spec.step[i]);
    f.h_lower_[i] = enclose(spec.H.lower[i]);
    f.h_upper_[i] = enclose(spec.H.upper[i]);
    if (spec.disturbance) {
      f.w_lower_[i] = enclose(spec.disturbance->lower[i]);
      f.w_upper_[i] = enclose(spec.disturbance->upper[i]);
      f.disturbed_[i] = spec.disturbance->lower[i] != spec.disturbance->upper[i];
    }
  }
  for (const RationalVector& shift : input_shift) f.input_shift_.push_back({enclose(shift[0]), enclose(shift[1])});
  for (std::size_t i = 0; i < 2; ++i) {
    const Integer lower = Ceil((spec.H.lower[i] - spec.offset[i]) / spec.step[i] + Rational(1, 2));
    const Integer upper = Floor((spec.H.upper[i] - spec.offset[i]) / spec.step[i] - Rational(1, 2));
    if (!lower.fits_slong_p() || !upper.fits_slong_p()) return std::nullopt;
    f.face_safe_lower_[i] = lower.get_si(), f.face_safe_upper_[i] = upper.get_si();
  }
  const Interval det = f.a_[0][0] * f.a_[1][1] - f.a_[0][1] * f.a_[1][0];
  if (!moderate || !det.CertainlyNonzero() || !f.step_[0].CertainlyPositive() || !f.step_[1].CertainlyPositive())
    return std::nullopt;
  f.flips_ = det.CertainlyNegative();
  f.k_ = k;
  return f;
}

IntervalPoint PlanarFilter::CellLower(std::int64_t c0, std::int64_t c1) const {
  const std::int64_t c[] = {c0, c1};
  IntervalPoint lower;
  for (std::size_t i = 0; i < 2; ++i) lower[i] = offset_[i] + Interval::Point(static_cast<double>(c[i]) - 0.5) * step_[i];
  return lower;
}

std::optional<std::int64_t> PlanarFilter::CellOf(std::size_t axis, Interval value) const {
  return DecidedFloor((value - offset_[axis]) / step_[axis] + Interval::Point(0.5));
}

void PlanarFilter::Clip(IntervalPolygon& polygon, const IntervalPoint& normal, Interval bound, bool& undecided) {
  // Sutherland–Hodgman on ν·y ≤ bound, every vertex certainly on one side of the line.
  std::vector<Interval> f;
  for (const IntervalVertex& v : polygon) {
    f.push_back(Dot(normal, v.at) - bound);
    if (!f.back().CertainlyNonzero()) {
      undecided = true;
      return;
    }
  }
  IntervalPolygon clipped;
  for (std::size_t k = 0; k < polygon.size(); ++k) {
    const std::size_t next = (k + 1) % polygon.size();
    const bool inside = f[k].CertainlyNegative(), next_inside = f[next].CertainlyNegative();
    if (inside) clipped.push_back(polygon[k]);
    if (inside != next_inside) {  // on the faces that both ends of the edge are on
      const Interval t = f[k] / (f[k] - f[next]);
      const IntervalPoint &a = polygon[k].at, &b = polygon[next].at;
      clipped.push_back({{a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])},
                         static_cast<std::uint8_t>(polygon[k].faces & polygon[next].faces)});
    }
  }
  polygon = std::move(clipped);
}

std::optional<IntervalPolygon> PlanarFilter::Knowledge(const Window& window, const std::array<std::int64_t, 2>& shift) const {
  const std::size_t cells = (window.size() + 1) / 3;
  const std::size_t last = 3 * (cells - 1);
  for (std::int64_t x : window)
    if (std::fabs(static_cast<double>(x)) >= kCellLimit) return std::nullopt;
  const IntervalPoint lower = CellLower(window[last] + shift[0], window[last + 1] + shift[1]);
  const IntervalPoint upper = {lower[0] + step_[0], lower[1] + step_[1]};
  IntervalPolygon x = {{{lower[0], lower[1]}, 0b0101}, {{upper[0], lower[1]}, 0b0110},
                       {{upper[0], upper[1]}, 0b1010}, {{lower[0], upper[1]}, 0b1001}};
  if (cells == 1) return x;
  if (cells != 2) return std::nullopt;
  // Z = A·cell(p) + B·u + W moved by shift·Δ: centre and generators.
  const IntervalPoint p_lower = CellLower(window[0], window[1]);
  IntervalPoint p_centre, centre;
  for (std::size_t i = 0; i < 2; ++i) p_centre[i] = p_lower[i] + step_[i] * Interval::Point(0.5);
  std::vector<IntervalPoint> generators;
  for (std::size_t j = 0; j < 2; ++j) {
    const Interval half = step_[j] * Interval::Point(0.5);
    generators.push_back({a_[0][j] * half, a_[1][j] * half});
  }
  for (std::size_t i = 0; i < 2; ++i) {
    centre[i] = a_[i][0] * p_centre[0] + a_[i][1] * p_centre[1] + input_shift_[static_cast<std::size_t>(window[2])][i] +
                Interval::Point(static_cast<double>(shift[i])) * step_[i];
    if (disturbed_[i] || !w_lower_[i].IsZero()) centre[i] = centre[i] + (w_lower_[i] + w_upper_[i]) * Interval::Point(0.5);
    if (disturbed_[i]) {
      IntervalPoint g{Interval{0, 0}, Interval{0, 0}};
      g[i] = (w_upper_[i] - w_lower_[i]) * Interval::Point(0.5);
      generators.push_back(g);
    }
  }
  bool undecided = false;
  bool axis_clipped[2] = {false, false};  // generators along one axis (A's zeros, W) give one face pair
  for (const IntervalPoint& g : generators) {
    const IntervalPoint normal = {-g[1], g[0]};
    if (normal[0].IsZero() && normal[1].IsZero()) continue;
    if (normal[0].IsZero() || normal[1].IsZero()) {
      bool& done = axis_clipped[normal[0].IsZero() ? 1 : 0];
      if (done) continue;
      done = true;
    }
    if (!normal[0].CertainlyNonzero() && !normal[1].CertainlyNonzero()) return std::nullopt;
    Interval support{0, 0};
    for (const IntervalPoint& h : generators) support = support + Abs(Dot(normal, h));
    const Interval at_centre = Dot(normal, centre);
    Clip(x, normal, at_centre + support, undecided);
    if (!undecided) Clip(x, {-normal[0], -normal[1]}, support - at_centre, undecided);
    if (undecided || x.size() < 3) return std::nullopt;
  }
  return x;
}

bool PlanarFilter::SafeBounds(const IntervalPolygon& x, const CellIndex& cell, std::vector<std::int64_t>& lower,
                              std::vector<std::int64_t>& upper) const {
  lower.clear(), upper.clear();
  for (std::size_t i = 0; i < 2; ++i) {
    Interval least = x.front().at[i], most = x.front().at[i];
    bool on_lower = false, on_upper = false;
    for (const IntervalVertex& v : x) {
      least = Min(least, v.at[i]), most = Max(most, v.at[i]);
      on_lower = on_lower || (v.faces >> (2 * i) & 1), on_upper = on_upper || (v.faces >> (2 * i + 1) & 1);
    }
    const Interval here = Interval::Point(static_cast<double>(cell[i]));
    // ceil((H.lower − least)/Δ + cell) and floor((H.upper − most)/Δ + cell); ceil = floor + 1
    // where the value is not an integer.
    std::int64_t l = face_safe_lower_[i], u = face_safe_upper_[i];
    if (!on_lower) {
      const std::optional<std::int64_t> f = DecidedFloor((h_lower_[i] - least) / step_[i] + here);
      if (!f) return false;
      l = *f + 1;
    }
    if (!on_upper) {
      const std::optional<std::int64_t> f = DecidedFloor((h_upper_[i] - most) / step_[i] + here);
      if (!f) return false;
      u = *f;
    }
    lower.push_back(l);
    upper.push_back(u);
  }
  return true;
}

bool PlanarFilter::Successors(const IntervalPolygon& x, PlanarSuccessors& out) const {
  out.clear();
  // Q = A·X counter-clockwise, with its outward edge normals ν_k and support values ν_k·q_k.
  std::vector<IntervalPoint> q;
  for (const IntervalVertex& v : x)
    q.push_back({a_[0][0] * v.at[0] + a_[0][1] * v.at[1], a_[1][0] * v.at[0] + a_[1][1] * v.at[1]});
  if (flips_) std::reverse(q.begin(), q.end());
  std::vector<IntervalPoint> normals;
  std::vector<Interval> support;
  IntervalPoint least = q.front(), most = q.front();
  for (std::size_t k = 0; k < q.size(); ++k) {
    const IntervalPoint& from = q[k];
    const IntervalPoint& to = q[(k + 1) % q.size()];
    normals.push_back({to[1] - from[1], from[0] - to[0]});
    support.push_back(Dot(normals.back(), from));
    for (std::size_t i = 0; i < 2; ++i) least[i] = Min(least[i], from[i]), most[i] = Max(most[i], from[i]);
  }
  out.first.push_back(0);
  for (const IntervalPoint& shift : input_shift_) {
    std::int64_t lo[2], hi[2];
    bool wider_than_k = false;
    for (std::size_t i = 0; i < 2; ++i) {
      Interval image_lower = least[i] + shift[i], image_upper = most[i] + shift[i];
      if (disturbed_[i] || !w_lower_[i].IsZero()) image_lower = image_lower + w_lower_[i], image_upper = image_upper + w_upper_[i];
      const std::optional<std::int64_t> l = CellOf(i, image_lower), h = CellOf(i, image_upper);
      if (!l || !h) return false;
      lo[i] = *l, hi[i] = *h;
      out.lower.push_back(lo[i]);
      out.upper.push_back(hi[i]);
      wider_than_k = wider_than_k || hi[i] - lo[i] > k_.upper[i] - k_.lower[i];
    }
    if (!wider_than_k) {
      for (std::int64_t c0 = lo[0]; c0 <= hi[0]; ++c0)
        for (std::int64_t c1 = lo[1]; c1 <= hi[1]; ++c1) {
          // The box cell(c) − B·v − W; the coordinate axes overlap it by construction of lo, hi.
          IntervalPoint box_lower = CellLower(c0, c1), box_upper;
          for (std::size_t i = 0; i < 2; ++i) {
            box_upper[i] = box_lower[i] + step_[i] - shift[i];
            box_lower[i] = box_lower[i] - shift[i];
            if (disturbed_[i] || !w_lower_[i].IsZero()) box_lower[i] = box_lower[i] - w_upper_[i], box_upper[i] = box_upper[i] - w_lower_[i];
          }
          bool separated = false, undecided = false;
          for (std::size_t k = 0; k < normals.size() && !separated; ++k) {
            const Interval gap = BoxMinimum(normals[k], box_lower, box_upper) - support[k];
            separated = gap.CertainlyPositive();
            undecided = undecided || !gap.CertainlyNegative();
          }
          if (!separated && undecided) return false;
          if (!separated) out.met.insert(out.met.end(), {c0, c1});
        }
    }
    out.first.push_back(static_cast<std::uint32_t>(out.met.size() / 2));
  }
  return true;
}

}  // namespace qsc::synth
