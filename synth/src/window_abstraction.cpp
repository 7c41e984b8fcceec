#include "qsc/synth/window_abstraction.hpp"

#include <algorithm>
#include <limits>
#include <map>
#include <stdexcept>
#include <unordered_map>

#include "qsc/synth/memory_budget.hpp"
#include "qsc/synth/polyhedron.hpp"

namespace qsc::synth {

Window WindowAbstraction::WindowOf(std::uint32_t node) const {
  std::vector<std::uint32_t> chain{node};
  while (chain.size() < cells(node)) chain.push_back(parent[chain.back()]);
  Window window;
  for (std::size_t k = chain.size(); k-- > 0;) {
    if (k + 1 < chain.size()) window.push_back(parent_input[chain[k]]);
    const CellIndex c = k_grid.Index(cell[chain[k]]);
    window.insert(window.end(), c.begin(), c.end());
  }
  return window;
}

namespace {

// Cells per axis that meet a coordinate range: from the cell holding its lower end to the cell
// holding its upper end (the one below it when the end is a face that is not attained).
void CandidateCells(const Spec& spec, std::size_t axis, const CoordinateRange& range, std::int64_t& lo,
                    std::int64_t& hi) {
  const Rational to_grid_lower = (*range.lower - spec.offset[axis]) / spec.step[axis] + Rational(1, 2);
  const Rational to_grid_upper = (*range.upper - spec.offset[axis]) / spec.step[axis] + Rational(1, 2);
  lo = Floor(to_grid_lower).get_si();
  hi = range.upper_attained ? Floor(to_grid_upper).get_si() : Ceil(to_grid_upper).get_si() - 1;
}

std::int64_t ToInt64(const Integer& value, const char* what) {
  if (!value.fits_slong_p()) throw SpecError("$.system.A", std::string("memory > 1: ") + what + " exceeds 64-bit integers");
  return value.get_si();
}

// Node ids by (current cell, class): a node is looked up once per transition. While classes ×
// cells stays within the budget, one dense row of cells per class (successors of neighbouring
// nodes are neighbouring cells); beyond it, open addressing over (cell, class) keys.
class NodeIndex {
 public:
  static constexpr std::uint64_t kEmpty = std::numeric_limits<std::uint64_t>::max();
  static constexpr std::uint32_t kAbsent = std::numeric_limits<std::uint32_t>::max();
  NodeIndex(std::uint32_t cells, std::uint64_t dense_budget)
      : cells_(cells), dense_budget_(dense_budget), keys_(1024, kEmpty), values_(1024) {}
  // The node of (cell, klass), or `fresh` (which is then stored) when it has none; `found` says which.
  std::uint32_t FindOrInsert(std::uint32_t cell, std::uint32_t klass, std::uint32_t fresh, bool& found) {
    if (dense_ && klass >= rows_.size()) {
      if ((std::uint64_t{klass} + 1) * cells_ > dense_budget_) {
        ToSparse();
      } else {
        rows_.resize(klass + 1);
      }
    }
    if (dense_) {
      std::vector<std::uint32_t>& row = rows_[klass];
      if (row.empty()) row.assign(cells_, kAbsent);
      found = row[cell] != kAbsent;
      if (!found) row[cell] = fresh;
      return row[cell];
    }
    return Sparse((std::uint64_t{cell} << 32) | klass, fresh, found);
  }

 private:
  std::uint32_t Sparse(std::uint64_t key, std::uint32_t fresh, bool& found) {
    if (2 * (size_ + 1) > keys_.size()) Grow();
    std::size_t slot = Slot(key);
    while (keys_[slot] != kEmpty) {
      if (keys_[slot] == key) return found = true, values_[slot];
      slot = (slot + 1) & (keys_.size() - 1);
    }
    keys_[slot] = key, values_[slot] = fresh, ++size_;
    return found = false, fresh;
  }
  void ToSparse() {
    dense_ = false;
    bool found = false;
    for (std::uint32_t klass = 0; klass < rows_.size(); ++klass)
      for (std::uint32_t cell = 0; cell < rows_[klass].size(); ++cell)
        if (rows_[klass][cell] != kAbsent) Sparse((std::uint64_t{cell} << 32) | klass, rows_[klass][cell], found);
    rows_ = {};
  }
  std::size_t Slot(std::uint64_t key) const {
    key ^= key >> 33, key *= 0xff51afd7ed558ccdULL, key ^= key >> 33;
    return static_cast<std::size_t>(key) & (keys_.size() - 1);
  }
  void Grow() {
    std::vector<std::uint64_t> keys(keys_.size() * 2, kEmpty);
    std::vector<std::uint32_t> values(keys.size());
    keys.swap(keys_), values.swap(values_);
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (keys[i] == kEmpty) continue;
      std::size_t slot = Slot(keys[i]);
      while (keys_[slot] != kEmpty) slot = (slot + 1) & (keys_.size() - 1);
      keys_[slot] = keys[i], values_[slot] = values[i];
    }
  }
  std::uint32_t cells_;
  std::uint64_t dense_budget_;
  bool dense_ = true;
  std::vector<std::vector<std::uint32_t>> rows_;
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> values_;
  std::size_t size_ = 0;
};

struct WindowClass {
  std::vector<std::uint32_t> offsets;  // ids of δ_1 … δ_{l−1}
  CellIndex cell;                      // the current cell its knowledge is stated at
  Polyhedron knowledge{0};
  // A node with current cell c is Safe when safe_lower <= c <= safe_upper on every axis.
  std::vector<std::int64_t> safe_lower, safe_upper;
};

// The successor structure of one (class, residue): per input, the cell range of the image and
// its met cells (relative to floor(A'c) of the node) with the class of each extended window.
struct Pattern {
  std::vector<std::int64_t> lower, upper;  // inputs × n
  std::vector<std::uint32_t> first;        // inputs + 1 offsets into the met entries
  std::vector<std::int64_t> met;           // n per entry
  std::vector<std::uint32_t> met_class;
};

struct VectorHash {
  std::size_t operator()(const std::vector<std::int64_t>& v) const {
    std::size_t h = 0x9e3779b97f4a7c15ULL;
    for (std::int64_t x : v) h = (h ^ static_cast<std::size_t>(x)) * 0x100000001b3ULL;
    return h;
  }
};

class Builder {
 public:
  Builder(const Spec& spec, unsigned memory, std::uint64_t dense_index_budget)
      : spec_(spec), memory_(memory), n_(spec.n()), k_(InnerCells(spec.K, spec.step, spec.offset)), k_grid_(k_),
        index_(k_grid_.size(), dense_index_budget) {
    for (const RationalVector& u : spec.inputs) {
      RationalVector b(n_, Rational(0));
      for (std::size_t i = 0; i < n_; ++i)
        for (std::size_t j = 0; j < u.size(); ++j) b[i] += spec.B[i][j] * u[j];
      input_shift_.push_back(std::move(b));
    }
    // A' = D⁻¹AD in cell units, as integers over one denominator.
    std::vector<Rational> entries;
    for (std::size_t i = 0; i < n_; ++i)
      for (std::size_t j = 0; j < n_; ++j) entries.push_back(spec.A[i][j] * spec.step[j] / spec.step[i]);
    const Integer q = CommonDenominator(entries);
    denominator_ = ToInt64(q, "the common denominator of A in cell units");
    for (const Rational& a : entries) {
      const Rational scaled = a * Rational(q);
      scaled_a_.push_back(ToInt64(scaled.get_num(), "A in cell units over its common denominator"));
    }
    // K's cell indices are within 2^40 (Grid), so with |A'| <= 2^60 the products stay in int128.
    for (std::int64_t a : scaled_a_)
      if (a > (std::int64_t{1} << 60) || a < -(std::int64_t{1} << 60))
        throw SpecError("$.system.A", "memory > 1: A in cell units over its common denominator exceeds 2^60");
  }

  WindowAbstraction Build(std::uint64_t memory_budget, const StepProgress& progress) {
    WindowAbstraction& r = result_;
    r.memory = memory_;
    r.n = n_;
    r.k_grid = k_grid_;
    {  // the start class: one-cell windows, knowledge = the cell
      WindowClass start;
      start.cell = CellIndex(n_, 0);
      start.knowledge = Polyhedron::Cell(spec_, start.cell);
      AddClass(std::move(start));
    }
    for (std::uint32_t c = 0; c < k_grid_.size(); ++c) NodeOf(c, 0, WindowAbstraction::kNoParent, 0);
    r.start_nodes = k_grid_.size();
    const std::uint32_t inputs = static_cast<std::uint32_t>(spec_.inputs.size());
    std::vector<std::uint64_t> offsets{0};
    std::vector<std::uint32_t> targets, list;
    std::vector<std::uint8_t> out;
    std::vector<std::int64_t> floor_a(n_), residue(n_ + 1), successor(n_);
    auto check_budget = [&] {
      CheckMemoryBudget("$.synthesis.memory", WindowSynthesisBytes(r.node_count(), targets.size()), memory_budget,
                        "memory " + std::to_string(memory_) + ": the synthesis over the " + std::to_string(r.node_count()) +
                            " nodes and " + std::to_string(targets.size()) + " transitions found so far");
    };
    for (std::uint32_t v = 0; v < r.node_count(); ++v) {
      if (v % (1u << 16) == 0) {
        check_budget();
        if (progress) progress("nodes", "expanded", v, r.node_count());
      }
      const CellIndex c = k_grid_.Index(r.cell[v]);
      const std::uint32_t klass = r.window_class[v];
      const WindowClass& wc = classes_[klass];
      bool safe = true;
      for (std::size_t i = 0; i < n_; ++i) safe = safe && c[i] >= wc.safe_lower[i] && c[i] <= wc.safe_upper[i];
      r.safe.push_back(safe);
      // floor(A'c) and the residue of A'c modulo the grid, which with the class fix the pattern.
      residue[n_] = klass;
      for (std::size_t i = 0; i < n_; ++i) {
        __int128 sum = 0;
        for (std::size_t j = 0; j < n_; ++j) sum += static_cast<__int128>(scaled_a_[i * n_ + j]) * c[j];
        __int128 f = sum / denominator_;
        if (f * denominator_ > sum) --f;
        floor_a[i] = static_cast<std::int64_t>(f);
        residue[i] = static_cast<std::int64_t>(sum - f * denominator_);
      }
      auto [it, fresh] = pattern_of_.try_emplace(residue, static_cast<std::uint32_t>(patterns_.size()));
      if (fresh) patterns_.push_back(MakePattern(v, c, floor_a));
      const Pattern& p = patterns_[it->second];
      for (std::uint32_t u = 0; u < inputs; ++u) {
        bool leaves = false;
        for (std::size_t i = 0; i < n_ && !leaves; ++i)
          leaves = floor_a[i] + p.lower[u * n_ + i] < k_.lower[i] || floor_a[i] + p.upper[u * n_ + i] > k_.upper[i];
        out.push_back(leaves);
        if (!leaves) {
          list.clear();
          for (std::uint32_t e = p.first[u]; e < p.first[u + 1]; ++e) {
            std::uint64_t id = 0;
            for (std::size_t i = 0; i < n_; ++i)
              id = id * static_cast<std::uint64_t>(k_grid_.extent(i)) +
                   static_cast<std::uint64_t>(floor_a[i] + p.met[e * n_ + i] - k_.lower[i]);
            list.push_back(NodeOf(static_cast<std::uint32_t>(id), p.met_class[e], v, u));
          }
          std::sort(list.begin(), list.end());
          targets.insert(targets.end(), list.begin(), list.end());
        }
        offsets.push_back(targets.size());
      }
    }
    check_budget();
    r.patterns = patterns_.size();
    r.graph = Abstraction::FromCsr(Grid(CellRange{{0}, {std::int64_t{r.node_count()} - 1}}), inputs, std::move(offsets),
                                   std::move(targets), std::move(out));
    return std::move(result_);
  }

 private:
  std::uint32_t NodeOf(std::uint32_t cell, std::uint32_t klass, std::uint32_t parent, std::uint32_t input) {
    WindowAbstraction& r = result_;
    if (r.cell.size() >= std::numeric_limits<std::uint32_t>::max() - 1)
      throw std::length_error("memory > 1: more than 2^32 nodes");
    bool found = false;
    const std::uint32_t node = index_.FindOrInsert(cell, klass, static_cast<std::uint32_t>(r.cell.size()), found);
    if (!found) {
      r.cell.push_back(cell);
      r.window_class.push_back(klass);
      r.parent.push_back(parent);
      r.parent_input.push_back(input);
    }
    return node;
  }

  std::uint32_t AddClass(WindowClass wc) {
    for (std::size_t i = 0; i < n_; ++i) {
      const CoordinateRange range = wc.knowledge.Range(i);
      const Rational origin = Rational(Integer(static_cast<long>(wc.cell[i]))) * spec_.step[i];
      // lower + (c − cell)Δ >= H.lower and upper + (c − cell)Δ <= H.upper.
      wc.safe_lower.push_back(ToInt64(Ceil((spec_.H.lower[i] - *range.lower + origin) / spec_.step[i]), "a Safe bound"));
      wc.safe_upper.push_back(ToInt64(Floor((spec_.H.upper[i] - *range.upper + origin) / spec_.step[i]), "a Safe bound"));
    }
    result_.class_length.push_back(static_cast<std::uint32_t>(wc.offsets.size() + 1));
    class_of_.emplace(wc.offsets, static_cast<std::uint32_t>(classes_.size()));
    classes_.push_back(std::move(wc));
    return static_cast<std::uint32_t>(classes_.size() - 1);
  }

  std::uint32_t OffsetId(const RationalVector& delta) {
    return offset_id_.try_emplace(delta, static_cast<std::uint32_t>(offset_id_.size())).first->second;
  }

  // The successor structure of node v (current cell c, floor(A'c)) under every input, which
  // every node of its class and residue shares translated by its own floor(A'c).
  Pattern MakePattern(std::uint32_t v, const CellIndex& c, const std::vector<std::int64_t>& floor_a) {
    const std::uint32_t klass = result_.window_class[v];
    RationalVector shift(n_), center(n_);
    for (std::size_t i = 0; i < n_; ++i) {
      shift[i] = Rational(Integer(static_cast<long>(c[i] - classes_[klass].cell[i]))) * spec_.step[i];
      center[i] = spec_.offset[i] + Rational(Integer(static_cast<long>(c[i]))) * spec_.step[i];
    }
    const Polyhedron knowledge = classes_[klass].knowledge.Translated(shift);
    const Polyhedron unforced = knowledge.Image(spec_.A, RationalVector(n_, Rational(0)), spec_.disturbance);
    std::vector<CoordinateRange> unforced_ranges;
    for (std::size_t i = 0; i < n_; ++i) unforced_ranges.push_back(unforced.Range(i));
    RationalVector image_of_center(n_, Rational(0));
    for (std::size_t i = 0; i < n_; ++i)
      for (std::size_t j = 0; j < n_; ++j) image_of_center[i] += spec_.A[i][j] * center[j];
    Pattern p;
    p.first.push_back(0);
    for (std::uint32_t u = 0; u < input_shift_.size(); ++u) {
      std::vector<CoordinateRange> ranges = unforced_ranges;
      CellIndex lo(n_), hi(n_);
      for (std::size_t i = 0; i < n_; ++i) {
        *ranges[i].lower += input_shift_[u][i];
        *ranges[i].upper += input_shift_[u][i];
        CandidateCells(spec_, i, ranges[i], lo[i], hi[i]);
        p.lower.push_back(lo[i] - floor_a[i]);
        p.upper.push_back(hi[i] - floor_a[i]);
      }
      const Polyhedron image = unforced.Translated(input_shift_[u]);
      for (CellIndex cell = lo;;) {
        Polyhedron met = image;
        met.Intersect(Polyhedron::Cell(spec_, cell));
        if (!met.Empty()) {
          std::vector<std::uint32_t> offsets = classes_[klass].offsets;
          RationalVector delta(n_);
          for (std::size_t i = 0; i < n_; ++i)
            delta[i] = (spec_.offset[i] + Rational(Integer(static_cast<long>(cell[i]))) * spec_.step[i] -
                        image_of_center[i] - input_shift_[u][i]) /
                       spec_.step[i];
          offsets.push_back(OffsetId(delta));
          const bool cut = offsets.size() + 1 > memory_;
          if (cut) offsets.erase(offsets.begin());
          const auto known = class_of_.find(offsets);
          std::uint32_t next_class = 0;
          if (known != class_of_.end()) {
            next_class = known->second;
          } else {
            WindowClass wc;
            wc.offsets = std::move(offsets);
            wc.cell = cell;
            if (cut) {
              Window window = result_.WindowOf(v);
              window.push_back(u);
              window.insert(window.end(), cell.begin(), cell.end());
              window.erase(window.begin(), window.begin() + static_cast<std::ptrdiff_t>(n_ + 1));
              wc.knowledge = Knowledge(window);
            } else {
              met.RemoveRedundant();
              wc.knowledge = std::move(met);
            }
            next_class = AddClass(std::move(wc));
          }
          for (std::size_t i = 0; i < n_; ++i) p.met.push_back(cell[i] - floor_a[i]);
          p.met_class.push_back(next_class);
        }
        std::size_t i = n_;
        while (i > 0 && cell[i - 1] == hi[i - 1]) cell[i - 1] = lo[i - 1], --i;
        if (i == 0) break;
        ++cell[i - 1];
      }
      p.first.push_back(static_cast<std::uint32_t>(p.met_class.size()));
    }
    return p;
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

  const Spec& spec_;
  unsigned memory_;
  std::size_t n_;
  CellRange k_;
  Grid k_grid_;
  std::vector<RationalVector> input_shift_;  // B·u per input
  std::int64_t denominator_ = 1;
  std::vector<std::int64_t> scaled_a_;  // denominator · A', row-major
  WindowAbstraction result_;
  NodeIndex index_;
  std::vector<WindowClass> classes_;
  std::map<std::vector<std::uint32_t>, std::uint32_t> class_of_;
  std::map<RationalVector, std::uint32_t> offset_id_;
  std::unordered_map<std::vector<std::int64_t>, std::uint32_t, VectorHash> pattern_of_;  // residue, class
  std::vector<Pattern> patterns_;
};

}  // namespace

WindowAbstraction BuildWindowAbstraction(const Spec& spec, unsigned memory, std::uint64_t dense_index_budget,
                                         std::uint64_t memory_budget, const StepProgress& progress) {
  if (memory < 1) throw std::invalid_argument("BuildWindowAbstraction: memory must be at least 1");
  return Builder(spec, memory, dense_index_budget).Build(memory_budget, progress);
}

}  // namespace qsc::synth
