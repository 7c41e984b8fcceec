#include "qsc/synth/window_abstraction.hpp"

#include <algorithm>
#include <map>

#include "qsc/synth/polyhedron.hpp"

namespace qsc::synth {
namespace {

Rational Face(const Spec& spec, std::size_t axis, std::int64_t k, const Rational& side) {
  return spec.offset[axis] + (Rational(Integer(static_cast<long>(k))) + side) * spec.step[axis];
}

// Cells per axis that meet a coordinate range: from the cell holding its lower end to the cell
// holding its upper end (the one below it when the end is a face that is not attained).
void CandidateCells(const Spec& spec, std::size_t axis, const CoordinateRange& range, std::int64_t& lo,
                    std::int64_t& hi) {
  const Rational to_grid_lower = (*range.lower - spec.offset[axis]) / spec.step[axis] + Rational(1, 2);
  const Rational to_grid_upper = (*range.upper - spec.offset[axis]) / spec.step[axis] + Rational(1, 2);
  lo = Floor(to_grid_lower).get_si();
  hi = range.upper_attained ? Floor(to_grid_upper).get_si() : Ceil(to_grid_upper).get_si() - 1;
}

class Builder {
 public:
  Builder(const Spec& spec, unsigned memory)
      : spec_(spec), memory_(memory), n_(spec.n()), k_(InnerCells(spec.K, spec.step, spec.offset)) {
    for (const RationalVector& u : spec.inputs) {
      RationalVector b(n_, Rational(0));
      for (std::size_t i = 0; i < n_; ++i)
        for (std::size_t j = 0; j < u.size(); ++j) b[i] += spec.B[i][j] * u[j];
      input_shift_.push_back(std::move(b));
    }
  }

  WindowAbstraction Build() {
    WindowAbstraction result;
    result.memory = memory_;
    result.n = n_;
    const Grid k_grid(k_);
    for (std::uint32_t c = 0; c < k_grid.size(); ++c) Find(k_grid.Index(c), [&](const Window& w) { return Knowledge(w); });
    result.start_nodes = k_grid.size();
    const std::uint32_t inputs = static_cast<std::uint32_t>(spec_.inputs.size());
    std::vector<std::vector<std::uint32_t>> successors;
    std::vector<std::uint8_t> out;
    for (std::uint32_t node = 0; node < windows_.size(); ++node) {
      const Polyhedron knowledge = knowledge_[node];
      result.safe.push_back(InsideH(knowledge));
      // One image per node: under input u it is translated by B·u, and so are its ranges.
      const Polyhedron unforced = knowledge.Image(spec_.A, RationalVector(n_, Rational(0)), spec_.disturbance);
      std::vector<CoordinateRange> unforced_ranges;
      for (std::size_t i = 0; i < n_; ++i) unforced_ranges.push_back(unforced.Range(i));
      for (std::uint32_t u = 0; u < inputs; ++u) {
        std::vector<std::uint32_t> list;
        std::vector<CoordinateRange> ranges = unforced_ranges;
        for (std::size_t i = 0; i < n_; ++i) {
          if (ranges[i].lower) *ranges[i].lower += input_shift_[u][i];
          if (ranges[i].upper) *ranges[i].upper += input_shift_[u][i];
        }
        const bool leaves = Leaves(ranges);
        out.push_back(leaves);
        if (!leaves) {
          ForEachMetCell(unforced.Translated(input_shift_[u]), ranges, [&](const CellIndex& cell, Polyhedron met) {
            Window next = windows_[node];
            next.push_back(u);
            next.insert(next.end(), cell.begin(), cell.end());
            const bool cut = (next.size() + 1) / (n_ + 1) > memory_;
            if (cut) next.erase(next.begin(), next.begin() + static_cast<std::ptrdiff_t>(n_ + 1));
            list.push_back(Find(next, [&](const Window& w) {
              if (cut) return Knowledge(w);
              met.RemoveRedundant();
              return met;
            }));
          });
          std::sort(list.begin(), list.end());
        }
        successors.push_back(std::move(list));
      }
    }
    result.windows = std::move(windows_);
    const std::uint32_t nodes = static_cast<std::uint32_t>(result.windows.size());
    result.graph = Abstraction::FromSuccessors(Grid(CellRange{{0}, {std::int64_t{nodes} - 1}}), inputs, successors,
                                               std::move(out));
    return result;
  }

 private:
  // The node of a window, made (with its knowledge) when it is new.
  template <class MakeKnowledge>
  std::uint32_t Find(const Window& window, MakeKnowledge&& make) {
    auto [it, inserted] = index_.try_emplace(window, static_cast<std::uint32_t>(windows_.size()));
    if (inserted) {
      windows_.push_back(window);
      knowledge_.push_back(make(window));
    }
    return it->second;
  }

  // From the oldest cell forward: cell(c_1), then image and next cell for every step.
  Polyhedron Knowledge(const Window& window) const {
    auto cell_at = [&](std::size_t k) {
      return CellIndex(window.begin() + static_cast<std::ptrdiff_t>(k * (n_ + 1)),
                       window.begin() + static_cast<std::ptrdiff_t>(k * (n_ + 1) + n_));
    };
    Polyhedron p = Polyhedron::Cell(spec_, cell_at(0));
    for (std::size_t k = 1; k * (n_ + 1) < window.size(); ++k) {
      const std::size_t u = static_cast<std::size_t>(window[k * (n_ + 1) - 1]);
      p = p.Image(spec_.A, input_shift_[u], spec_.disturbance);
      p.Intersect(Polyhedron::Cell(spec_, cell_at(k)));
      p.RemoveRedundant();
    }
    return p;
  }

  // Some point of the image (its coordinate ranges) outside the half-open box of K's cells: below the lower face of its first cell,
  // or on or above the upper face of its last.
  bool Leaves(const std::vector<CoordinateRange>& ranges) const {
    for (std::size_t i = 0; i < n_; ++i) {
      const CoordinateRange& r = ranges[i];
      if (!r.lower || !r.upper) return true;
      if (*r.lower < Face(spec_, i, k_.lower[i], Rational(-1, 2))) return true;
      const Rational top = Face(spec_, i, k_.upper[i], Rational(1, 2));
      if (*r.upper > top || (*r.upper == top && r.upper_attained)) return true;
    }
    return false;
  }

  // The closure of the knowledge inside the closed H box.
  bool InsideH(const Polyhedron& knowledge) const {
    for (std::size_t i = 0; i < n_; ++i) {
      const CoordinateRange r = knowledge.Range(i);
      if (!r.lower || !r.upper || *r.lower < spec_.H.lower[i] || *r.upper > spec_.H.upper[i]) return false;
    }
    return true;
  }

  // f(cell, image ∩ cell) for every cell the image (with these ranges) meets, in lexicographic order.
  template <class F>
  void ForEachMetCell(const Polyhedron& image, const std::vector<CoordinateRange>& ranges, F&& f) const {
    CellIndex lo(n_), hi(n_);
    for (std::size_t i = 0; i < n_; ++i) CandidateCells(spec_, i, ranges[i], lo[i], hi[i]);
    for (CellIndex cell = lo;;) {
      Polyhedron met = image;
      met.Intersect(Polyhedron::Cell(spec_, cell));
      if (!met.Empty()) f(cell, std::move(met));
      std::size_t i = n_;
      while (i > 0 && cell[i - 1] == hi[i - 1]) cell[i - 1] = lo[i - 1], --i;
      if (i == 0) break;
      ++cell[i - 1];
    }
  }

  const Spec& spec_;
  unsigned memory_;
  std::size_t n_;
  CellRange k_;
  std::vector<RationalVector> input_shift_;  // B·u per input
  std::map<Window, std::uint32_t> index_;
  std::vector<Window> windows_;
  std::vector<Polyhedron> knowledge_;
};

}  // namespace

WindowAbstraction BuildWindowAbstraction(const Spec& spec, unsigned memory) {
  if (memory < 1) throw std::invalid_argument("BuildWindowAbstraction: memory must be at least 1");
  return Builder(spec, memory).Build();
}

}  // namespace qsc::synth
