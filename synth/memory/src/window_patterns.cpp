#include "qsc/synth/memory/window_patterns.hpp"

namespace qsc::synth {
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

// The heap a block of `bytes` takes with glibc's malloc: its size and an 8-byte header in
// 16-byte steps, at least 32.
std::uint64_t Chunk(std::uint64_t bytes) { return bytes == 0 ? 0 : std::max<std::uint64_t>(32, (bytes + 8 + 15) / 16 * 16); }

// The heap bytes of an exact number beyond its own size: the limbs of its numerator and denominator.
std::uint64_t RationalBytes(const Rational& x) {
  return Chunk(sizeof(mp_limb_t) * static_cast<std::uint64_t>(x.get_num_mpz_t()->_mp_alloc)) +
         Chunk(sizeof(mp_limb_t) * static_cast<std::uint64_t>(x.get_den_mpz_t()->_mp_alloc));
}

template <class T>
std::uint64_t VectorBytes(const std::vector<T>& v) {
  return Chunk(sizeof(T) * v.capacity());
}

std::uint64_t PolyhedronBytes(const Polyhedron& p) {
  std::uint64_t bytes = VectorBytes(p.rows());
  for (const LinearRow& row : p.rows()) {
    bytes += RationalBytes(row.b) + VectorBytes(row.a);
    for (const Rational& a : row.a) bytes += RationalBytes(a);
  }
  return bytes;
}

// A std::map node or hash table entry besides its key and value: links, colour or hash, header.
constexpr std::uint64_t kMapEntryBytes = 48;

RationalVector CenterOf(const Spec& spec, const CellIndex& c) {
  RationalVector center(c.size());
  for (std::size_t i = 0; i < c.size(); ++i)
    center[i] = spec.offset[i] + Rational(Integer(static_cast<long>(c[i]))) * spec.step[i];
  return center;
}

}  // namespace

Window ExtendedWindow(const Window& window, std::uint32_t u, const CellIndex& cell, unsigned memory) {
  const std::size_t n = cell.size();
  Window next = window;
  next.push_back(u);
  next.insert(next.end(), cell.begin(), cell.end());
  if ((next.size() + 1) / (n + 1) > memory) next.erase(next.begin(), next.begin() + static_cast<std::ptrdiff_t>(n + 1));
  return next;
}

std::size_t WindowPatterns::VectorHash::operator()(const std::vector<std::int64_t>& v) const {
  std::size_t h = 0x9e3779b97f4a7c15ULL;
  for (std::int64_t x : v) h = (h ^ static_cast<std::size_t>(x)) * 0x100000001b3ULL;
  return h;
}

WindowPatterns::WindowPatterns(const Spec& spec, unsigned memory)
    : spec_(spec), memory_(memory), n_(spec.n()), k_(InnerCells(spec.K, spec.step, spec.offset)), k_grid_(k_) {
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
  Class start;  // one-cell windows, knowledge = the cell
  start.cell = CellIndex(n_, 0);
  start.knowledge = Polyhedron::Cell(spec_, start.cell);
  AddClass(std::move(start));
}

bool WindowPatterns::Safe(std::uint32_t klass, const CellIndex& c) const {
  const Class& wc = classes_[klass];
  for (std::size_t i = 0; i < n_; ++i)
    if (c[i] < wc.safe_lower[i] || c[i] > wc.safe_upper[i]) return false;
  return true;
}

const WindowPattern& WindowPatterns::PatternOf(std::uint32_t klass, const CellIndex& c, std::vector<std::int64_t>& floor_a,
                                               const std::function<Window()>& window_of_node) {
  // floor(A'c) and the residue of A'c modulo the grid, which with the class fix the pattern.
  std::vector<std::int64_t> residue(n_ + 1);
  floor_a.resize(n_);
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
  if (fresh) {
    // MakePattern may add classes, which does not touch patterns_.
    WindowPattern p = MakePattern(klass, c, floor_a, window_of_node);
    bytes_ += sizeof(WindowPattern) + VectorBytes(p.lower) + VectorBytes(p.upper) + VectorBytes(p.first) + VectorBytes(p.met) +
              VectorBytes(p.met_class) + 2 * (VectorBytes(residue) + sizeof(residue)) + kMapEntryBytes;
    patterns_.push_back(std::move(p));
    pattern_residue_.push_back(std::move(residue));
  }
  return patterns_[it->second];
}

bool WindowPatterns::Leaves(const WindowPattern& p, const std::vector<std::int64_t>& floor_a, std::uint32_t u) const {
  for (std::size_t i = 0; i < n_; ++i)
    if (floor_a[i] + p.lower[u * n_ + i] < k_.lower[i] || floor_a[i] + p.upper[u * n_ + i] > k_.upper[i]) return true;
  return false;
}

std::uint32_t WindowPatterns::AddClass(Class wc) {
  for (std::size_t i = 0; i < n_; ++i) {
    const CoordinateRange range = wc.knowledge.Range(i);
    const Rational origin = Rational(Integer(static_cast<long>(wc.cell[i]))) * spec_.step[i];
    // lower + (c − cell)Δ >= H.lower and upper + (c − cell)Δ <= H.upper.
    wc.safe_lower.push_back(ToInt64(Ceil((spec_.H.lower[i] - *range.lower + origin) / spec_.step[i]), "a Safe bound"));
    wc.safe_upper.push_back(ToInt64(Floor((spec_.H.upper[i] - *range.upper + origin) / spec_.step[i]), "a Safe bound"));
  }
  class_of_.emplace(wc.offsets, static_cast<std::uint32_t>(classes_.size()));
  bytes_ += sizeof(Class) + 2 * VectorBytes(wc.offsets) + sizeof(wc.offsets) + VectorBytes(wc.cell) +
            PolyhedronBytes(wc.knowledge) + VectorBytes(wc.safe_lower) + VectorBytes(wc.safe_upper) + kMapEntryBytes;
  classes_.push_back(std::move(wc));
  return static_cast<std::uint32_t>(classes_.size() - 1);
}

std::uint32_t WindowPatterns::OffsetId(const RationalVector& delta) {
  const auto [it, fresh] = offset_id_.try_emplace(delta, static_cast<std::uint32_t>(offset_id_.size()));
  if (fresh) {
    offset_of_id_.push_back(&it->first);
    bytes_ += VectorBytes(it->first) + kMapEntryBytes + sizeof(std::uint32_t) + sizeof(const RationalVector*);
    for (const Rational& x : delta) bytes_ += RationalBytes(x);
  }
  return it->second;
}

// δ of a step from cell `from` under input u to cell `to`, in cell units.
RationalVector WindowPatterns::Offset(const CellIndex& from, std::uint32_t u, const CellIndex& to) const {
  const RationalVector center = CenterOf(spec_, from), target = CenterOf(spec_, to);
  RationalVector delta(n_);
  for (std::size_t i = 0; i < n_; ++i) {
    Rational image = input_shift_[u][i];
    for (std::size_t j = 0; j < n_; ++j) image += spec_.A[i][j] * center[j];
    delta[i] = (target[i] - image) / spec_.step[i];
  }
  return delta;
}

std::uint32_t WindowPatterns::ClassOf(std::vector<std::uint32_t> offsets, const CellIndex& cell,
                                      const std::function<Polyhedron()>& knowledge) {
  if (const auto known = class_of_.find(offsets); known != class_of_.end()) return known->second;
  Class wc;
  wc.offsets = std::move(offsets);
  wc.cell = cell;
  wc.knowledge = knowledge();
  return AddClass(std::move(wc));
}

std::uint32_t WindowPatterns::ClassOfWindow(const Window& window) {
  std::vector<std::uint32_t> offsets;
  auto cell_at = [&](std::size_t k) {
    return CellIndex(window.begin() + static_cast<std::ptrdiff_t>(k * (n_ + 1)),
                     window.begin() + static_cast<std::ptrdiff_t>(k * (n_ + 1) + n_));
  };
  const std::size_t cells = (window.size() + 1) / (n_ + 1);
  for (std::size_t k = 1; k < cells; ++k)
    offsets.push_back(OffsetId(Offset(cell_at(k - 1), static_cast<std::uint32_t>(window[k * (n_ + 1) - 1]), cell_at(k))));
  return ClassOf(std::move(offsets), cell_at(cells - 1), [&] { return Knowledge(window); });
}

std::string WindowPatterns::ClassKey(std::uint32_t klass) const {
  std::string key;
  for (std::uint32_t id : classes_[klass].offsets) {
    for (const Rational& x : *offset_of_id_[id]) key += ToString(x) + ",";
    key += ";";
  }
  return key;
}

std::vector<std::string> WindowPatterns::PatternKeys() const {
  std::vector<std::string> keys;
  for (const std::vector<std::int64_t>& residue : pattern_residue_) {
    std::string key = ClassKey(static_cast<std::uint32_t>(residue[n_])) + "|";
    for (std::size_t i = 0; i < n_; ++i) key += std::to_string(residue[i]) + ",";
    keys.push_back(std::move(key));
  }
  return keys;
}

// The successor structure of a node of class `klass` at current cell c (floor(A'c)) under every
// input, which every node of its class and residue shares translated by its own floor(A'c).
WindowPattern WindowPatterns::MakePattern(std::uint32_t klass, const CellIndex& c, const std::vector<std::int64_t>& floor_a,
                                          const std::function<Window()>& window_of_node) {
  RationalVector shift(n_);
  for (std::size_t i = 0; i < n_; ++i)
    shift[i] = Rational(Integer(static_cast<long>(c[i] - classes_[klass].cell[i]))) * spec_.step[i];
  const std::vector<std::uint32_t> class_offsets = classes_[klass].offsets;  // classes_ may grow below
  const Polyhedron knowledge = classes_[klass].knowledge.Translated(shift);
  const Polyhedron unforced = knowledge.Image(spec_.A, RationalVector(n_, Rational(0)), spec_.disturbance);
  std::vector<CoordinateRange> unforced_ranges;
  for (std::size_t i = 0; i < n_; ++i) unforced_ranges.push_back(unforced.Range(i));
  WindowPattern p;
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
    // An image wider than K leaves it from every node this pattern serves: no cell to enumerate.
    bool wider_than_k = false;
    for (std::size_t i = 0; i < n_; ++i) wider_than_k = wider_than_k || hi[i] - lo[i] > k_.upper[i] - k_.lower[i];
    if (wider_than_k) {
      p.first.push_back(static_cast<std::uint32_t>(p.met_class.size()));
      continue;
    }
    const Polyhedron image = unforced.Translated(input_shift_[u]);
    for (CellIndex cell = lo;;) {
      Polyhedron met = image;
      met.Intersect(Polyhedron::Cell(spec_, cell));
      if (!met.Empty()) {
        std::vector<std::uint32_t> offsets = class_offsets;
        offsets.push_back(OffsetId(Offset(c, u, cell)));
        const bool cut = offsets.size() + 1 > memory_;
        if (cut) offsets.erase(offsets.begin());
        const std::uint32_t next_class = ClassOf(std::move(offsets), cell, [&] {
          if (!cut) {
            met.RemoveRedundant();
            return std::move(met);
          }
          return Knowledge(ExtendedWindow(window_of_node(), u, cell, memory_));
        });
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
Polyhedron WindowPatterns::Knowledge(const Window& window) const {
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

}  // namespace qsc::synth
