#include "qsc/synth/memory/window_patterns.hpp"

#include "planar_filter.hpp"
#include "qsc/synth/memory/knowledge.hpp"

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

std::uint64_t KeyHash(const std::int64_t* key, std::size_t length) {
  std::uint64_t h = 0x9e3779b97f4a7c15ULL;
  for (std::size_t k = 0; k < length; ++k) h = (h ^ static_cast<std::uint64_t>(key[k])) * 0xbf58476d1ce4e5b9ULL, h ^= h >> 31;
  return h;
}

constexpr std::size_t kPatternsBeforeJudging = 256;

constexpr std::uint32_t kNoOffset = static_cast<std::uint32_t>(-1), kNoClass = static_cast<std::uint32_t>(-1);

}  // namespace

Window ExtendedWindow(const Window& window, std::uint32_t u, const CellIndex& cell, unsigned memory) {
  const std::size_t n = cell.size();
  Window next = window;
  next.push_back(u);
  next.insert(next.end(), cell.begin(), cell.end());
  if ((next.size() + 1) / (n + 1) > memory) next.erase(next.begin(), next.begin() + static_cast<std::ptrdiff_t>(n + 1));
  return next;
}

WindowPatterns::WindowPatterns(const Spec& spec, unsigned memory, WindowGeometry geometry)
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
  // The offset of a step, δ = to − A'from − β_u, is an exact rational vector, but with A'from =
  // floor + r/q (r in [0, q)) and β_u written over a representative input g of the inputs whose
  // β differ from β_g by a multiple of 1/q, δ = t − ρ/q − β_g with integers ρ in [0, q) and t:
  // two steps have one δ exactly when they have one (g, ρ, t), which is the key of δ.
  for (std::size_t u = 0; u < spec.inputs.size(); ++u) {
    RationalVector beta(n_);
    for (std::size_t i = 0; i < n_; ++i) {
      Rational image = input_shift_[u][i] - spec.offset[i];
      for (std::size_t j = 0; j < n_; ++j) image += spec.A[i][j] * spec.offset[j];
      beta[i] = image / spec.step[i];
    }
    std::uint32_t group = static_cast<std::uint32_t>(u);
    std::vector<std::int64_t> shift(n_, 0), carry(n_, 0);
    for (std::uint32_t g = 0; g < u && group == u; ++g) {
      if (beta_group_[g] != g) continue;
      bool multiple = true;
      for (std::size_t i = 0; i < n_ && multiple; ++i) {
        const Rational d = (beta[i] - beta_[g][i]) * Rational(q);
        multiple = d.get_den() == 1;
        if (multiple) {
          const Integer whole = d.get_num(), rest = whole - Integer(Floor(Rational(whole, q))) * q;
          shift[i] = ToInt64(rest, "an input's offset in cell units");
          carry[i] = ToInt64(Integer((whole - rest) / q), "an input's offset in cell units");
        }
      }
      if (multiple) group = g;
    }
    if (group == u) std::fill(shift.begin(), shift.end(), 0), std::fill(carry.begin(), carry.end(), 0);
    beta_.push_back(std::move(beta));
    beta_group_.push_back(group);
    beta_shift_.insert(beta_shift_.end(), shift.begin(), shift.end());
    beta_carry_.insert(beta_carry_.end(), carry.begin(), carry.end());
  }
  if (std::optional<PlanarFilter> planar = geometry == WindowGeometry::kFiltered ? PlanarFilter::For(spec, k_, input_shift_) : std::nullopt)
    planar_ = std::make_unique<PlanarFilter>(std::move(*planar)), planar_successors_ = std::make_unique<PlanarSuccessors>();
  Class start;  // one-cell windows, knowledge = the cell
  start.window = Window(n_, 0);
  start.knowledge = Polyhedron::Cell(spec_, start.window);
  AddClass(std::move(start));
}

WindowPatterns::~WindowPatterns() = default;

CellIndex WindowPatterns::ClassCell(std::uint32_t klass) const {
  const Window& w = classes_[klass].window;
  return CellIndex(w.end() - static_cast<std::ptrdiff_t>(n_), w.end());
}

void WindowPatterns::SplitImage(const CellIndex& c, std::size_t i, __int128& floor, __int128& residue) const {
  __int128 sum = 0;
  for (std::size_t j = 0; j < n_; ++j) sum += static_cast<__int128>(scaled_a_[i * n_ + j]) * c[j];
  floor = sum / denominator_;
  if (floor * denominator_ > sum) --floor;
  residue = sum - floor * denominator_;
}

const Polyhedron& WindowPatterns::ExactKnowledge(std::uint32_t klass) {
  Class& wc = classes_[klass];
  if (!wc.knowledge) {
    wc.knowledge = WindowKnowledge(spec_, wc.window);
    bytes_ += PolyhedronBytes(*wc.knowledge);
  }
  return *wc.knowledge;
}

void WindowPatterns::ComputeSafeBounds(std::uint32_t klass) {
  const CellIndex cell = ClassCell(klass);
  std::vector<std::int64_t> lower, upper;
  std::optional<IntervalPolygon> x;
  if (planar_) x = planar_->Knowledge(classes_[klass].window, {0, 0});
  if (!x || !planar_->SafeBounds(*x, cell, lower, upper)) {
    lower.clear(), upper.clear();
    const Polyhedron& knowledge = ExactKnowledge(klass);
    for (std::size_t i = 0; i < n_; ++i) {
      const CoordinateRange range = knowledge.Range(i);
      const Rational origin = Rational(Integer(static_cast<long>(cell[i]))) * spec_.step[i];
      // lower + (c − cell)Δ >= H.lower and upper + (c − cell)Δ <= H.upper.
      lower.push_back(ToInt64(Ceil((spec_.H.lower[i] - *range.lower + origin) / spec_.step[i]), "a Safe bound"));
      upper.push_back(ToInt64(Floor((spec_.H.upper[i] - *range.upper + origin) / spec_.step[i]), "a Safe bound"));
    }
  }
  Class& wc = classes_[klass];
  wc.safe_lower = std::move(lower);
  wc.safe_upper = std::move(upper);
  bytes_ += VectorBytes(wc.safe_lower) + VectorBytes(wc.safe_upper);
}

bool WindowPatterns::Safe(std::uint32_t klass, const CellIndex& c) {
  if (classes_[klass].safe_lower.empty()) ComputeSafeBounds(klass);
  const Class& wc = classes_[klass];
  for (std::size_t i = 0; i < n_; ++i)
    if (c[i] < wc.safe_lower[i] || c[i] > wc.safe_upper[i]) return false;
  return true;
}

AheadGeometry::AheadGeometry() = default;
AheadGeometry::~AheadGeometry() = default;
AheadGeometry::AheadGeometry(AheadGeometry&&) noexcept = default;
AheadGeometry& AheadGeometry::operator=(AheadGeometry&&) noexcept = default;

bool WindowPatterns::WorthComputingAhead() const {
  return planar_ && patterns_.size() >= kPatternsBeforeJudging && pattern_hits_ == 0;
}

void WindowPatterns::Ahead(std::uint32_t klass, const CellIndex& c, AheadGeometry& node) const {
  const Window& window = classes_[klass].window;
  node.window.assign(window.begin(), window.end());
  node.shift = {c[0] - window[window.size() - 2], c[1] - window[window.size() - 1]};
}

void WindowPatterns::ComputeAhead(AheadGeometry& node) const {
  if (!node.successors) node.successors = std::make_unique<PlanarSuccessors>();
  const std::optional<IntervalPolygon> x = planar_->Knowledge(node.window, node.shift);
  node.decided = x && planar_->Successors(*x, *node.successors);
}

const WindowPattern& WindowPatterns::PatternOf(std::uint32_t klass, const CellIndex& c, std::vector<std::int64_t>& floor_a,
                                               const std::function<Window()>& window_of_node, const AheadGeometry* ahead) {
  // floor(A'c) and the residue of A'c modulo the grid, which with the class fix the pattern.
  std::vector<std::int64_t> residue(n_ + 1);
  floor_a.resize(n_);
  residue[n_] = klass;
  for (std::size_t i = 0; i < n_; ++i) {
    __int128 f, r;
    SplitImage(c, i, f, r);
    floor_a[i] = static_cast<std::int64_t>(f);
    residue[i] = static_cast<std::int64_t>(r);
  }
  auto [it, fresh] = pattern_of_.try_emplace(residue, static_cast<std::uint32_t>(patterns_.size()));
  bool filtered = false;
  if (!fresh) {
    ++pattern_hits_;
    if (!patterns_[it->second].first.empty()) return patterns_[it->second];
    MakePattern(klass, c, floor_a, window_of_node, ahead, filtered, unkept_);  // one not kept: again
    return unkept_;
  }
  // With generic data every node has a (class, residue) of its own and a pattern is never used
  // again: once many were made without a single reuse, they are no longer kept, and each is made
  // in the storage of the one before.
  const bool keep = patterns_.size() < kPatternsBeforeJudging || pattern_hits_ > 0;
  WindowPattern kept;
  WindowPattern& p = keep ? kept : unkept_;
  // MakePattern may add classes, which does not touch patterns_.
  MakePattern(klass, c, floor_a, window_of_node, ahead, filtered, p);
  filtered_patterns_ += filtered;
  ahead_patterns_ += filtered && ahead != nullptr;
  bytes_ += 2 * (VectorBytes(residue) + sizeof(residue)) + kMapEntryBytes + sizeof(WindowPattern);
  pattern_residue_.push_back(std::move(residue));
  if (!keep) {
    patterns_.emplace_back();
    return unkept_;
  }
  bytes_ += VectorBytes(p.lower) + VectorBytes(p.upper) + VectorBytes(p.first) + VectorBytes(p.met) + VectorBytes(p.met_class);
  patterns_.push_back(std::move(p));
  ++kept_patterns_;
  return patterns_.back();
}

bool WindowPatterns::Leaves(const WindowPattern& p, const std::vector<std::int64_t>& floor_a, std::uint32_t u) const {
  for (std::size_t i = 0; i < n_; ++i)
    if (floor_a[i] + p.lower[u * n_ + i] < k_.lower[i] || floor_a[i] + p.upper[u * n_ + i] > k_.upper[i]) return true;
  return false;
}

std::uint32_t WindowPatterns::AddClass(Class wc) {
  if (wc.offsets.size() == 1) {
    class_of_offset_[wc.offsets[0]] = static_cast<std::uint32_t>(classes_.size());
  } else {
    class_of_.emplace(wc.offsets, static_cast<std::uint32_t>(classes_.size()));
  }
  bytes_ += sizeof(Class) + 2 * VectorBytes(wc.offsets) + sizeof(wc.offsets) + VectorBytes(wc.window) + kMapEntryBytes;
  if (wc.knowledge) bytes_ += PolyhedronBytes(*wc.knowledge);
  classes_.push_back(std::move(wc));
  return static_cast<std::uint32_t>(classes_.size() - 1);
}

WindowPatterns::ImageSplit WindowPatterns::SplitOf(const CellIndex& c) const {
  ImageSplit split;
  for (std::size_t i = 0; i < n_; ++i) SplitImage(c, i, split.floor[i], split.residue[i]);
  return split;
}

std::uint32_t WindowPatterns::OffsetId(const CellIndex& from, std::uint32_t u, const CellIndex& to) {
  return OffsetId(SplitOf(from), u, to);
}

std::uint32_t WindowPatterns::OffsetId(const ImageSplit& from, std::uint32_t u, const CellIndex& to) {
  const std::size_t length = 2 * n_ + 1;
  std::int64_t key[2 * kMaxDimension + 1];
  key[0] = beta_group_[u];
  for (std::size_t i = 0; i < n_; ++i) {
    __int128 rho = from.residue[i] + beta_shift_[u * n_ + i];
    const int carry = rho >= denominator_ ? 1 : 0;
    rho -= carry * static_cast<__int128>(denominator_);
    key[1 + i] = static_cast<std::int64_t>(rho);
    key[1 + n_ + i] = static_cast<std::int64_t>(to[i] - from.floor[i] - beta_carry_[u * n_ + i] - carry);
  }
  const std::uint32_t ids = static_cast<std::uint32_t>(offset_keys_.size() / length);
  if (2 * (std::uint64_t{ids} + 1) > offset_slots_.size()) {  // at most half full
    offset_slots_.assign(std::max<std::size_t>(64, 2 * offset_slots_.size()), kNoOffset);
    for (std::uint32_t id = 0; id < ids; ++id) {
      std::size_t slot = KeyHash(&offset_keys_[id * length], length) & (offset_slots_.size() - 1);
      while (offset_slots_[slot] != kNoOffset) slot = (slot + 1) & (offset_slots_.size() - 1);
      offset_slots_[slot] = id;
    }
  }
  std::size_t slot = KeyHash(key, length) & (offset_slots_.size() - 1);
  for (;; slot = (slot + 1) & (offset_slots_.size() - 1)) {
    const std::uint32_t id = offset_slots_[slot];
    if (id == kNoOffset) break;
    const std::int64_t* stored = &offset_keys_[id * length];
    std::size_t k = 0;
    while (k < length && stored[k] == key[k]) ++k;  // a few words: no call to memcmp
    if (k == length) return id;
  }
  offset_slots_[slot] = ids;
  offset_keys_.insert(offset_keys_.end(), key, key + length);
  bytes_ += length * sizeof(std::int64_t) + 2 * sizeof(std::uint32_t) + sizeof(std::uint32_t);
  return ids;
}

RationalVector WindowPatterns::OffsetValue(std::uint32_t id) const {
  const std::int64_t* key = &offset_keys_[id * (2 * n_ + 1)];
  RationalVector delta(n_);
  for (std::size_t i = 0; i < n_; ++i)
    delta[i] = Rational(Integer(static_cast<long>(key[1 + n_ + i]))) -
               Rational(Integer(static_cast<long>(key[1 + i])), Integer(static_cast<long>(denominator_))) -
               beta_[static_cast<std::size_t>(key[0])][i];
  return delta;
}

std::uint32_t WindowPatterns::ClassOf(const std::vector<std::uint32_t>& offsets, const std::function<Window()>& window,
                                      Polyhedron* knowledge) {
  const bool single = offsets.size() == 1;
  if (single) {
    if (offsets[0] >= class_of_offset_.size()) class_of_offset_.resize(std::max<std::size_t>(offsets[0] + 1, 2 * class_of_offset_.size()), kNoClass);
    if (class_of_offset_[offsets[0]] != kNoClass) return class_of_offset_[offsets[0]];
  } else if (const auto known = class_of_.find(offsets); known != class_of_.end()) {
    return known->second;
  }
  Class wc;
  wc.offsets = offsets;  // copied only here: nearly every call finds its class
  wc.window = window();
  if (knowledge) wc.knowledge = std::move(*knowledge);
  return AddClass(std::move(wc));
}

std::uint32_t WindowPatterns::ClassOfWindow(const Window& window) {
  std::vector<std::uint32_t> offsets;
  const std::size_t cells = (window.size() + 1) / (n_ + 1);
  for (std::size_t k = 1; k < cells; ++k)
    offsets.push_back(OffsetId(WindowCell(window, n_, k - 1), static_cast<std::uint32_t>(window[k * (n_ + 1) - 1]),
                               WindowCell(window, n_, k)));
  return ClassOf(offsets, [&] { return window; }, nullptr);
}

std::string WindowPatterns::ClassKey(std::uint32_t klass) const {
  std::string key;
  for (std::uint32_t id : classes_[klass].offsets) {
    for (const Rational& x : OffsetValue(id)) key += ToString(x) + ",";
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
void WindowPatterns::MakePattern(std::uint32_t klass, const CellIndex& c, const std::vector<std::int64_t>& floor_a,
                                 const std::function<Window()>& window_of_node, const AheadGeometry* ahead,
                                 bool& filtered, WindowPattern& p) {
  std::optional<Window> node_window;
  auto extended = [&](std::uint32_t u, const CellIndex& cell) {
    if (!node_window) node_window = window_of_node();
    return ExtendedWindow(*node_window, u, cell, memory_);
  };
  p.clear();
  filtered = planar_ && MakeFilteredPattern(klass, c, floor_a, extended, ahead, p);
  if (filtered) return;
  p.clear();
  const CellIndex class_cell = ClassCell(klass);
  RationalVector shift(n_);
  for (std::size_t i = 0; i < n_; ++i) shift[i] = Rational(Integer(static_cast<long>(c[i] - class_cell[i]))) * spec_.step[i];
  const std::vector<std::uint32_t> class_offsets = classes_[klass].offsets;  // classes_ may grow below
  const ImageSplit from = SplitOf(c);
  const Polyhedron knowledge = ExactKnowledge(klass).Translated(shift);
  const Polyhedron unforced = knowledge.Image(spec_.A, RationalVector(n_, Rational(0)), spec_.disturbance);
  std::vector<CoordinateRange> unforced_ranges;
  for (std::size_t i = 0; i < n_; ++i) unforced_ranges.push_back(unforced.Range(i));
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
        std::vector<std::uint32_t>& offsets = offsets_scratch_;
        offsets.assign(class_offsets.begin(), class_offsets.end());
        offsets.push_back(OffsetId(from, u, cell));
        const bool cut = offsets.size() + 1 > memory_;
        if (cut) offsets.erase(offsets.begin());
        if (!cut) met.RemoveRedundant();
        const std::uint32_t next_class = ClassOf(offsets, [&] { return extended(u, cell); }, cut ? nullptr : &met);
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
}

// The same pattern from the planar filter, when it decides every predicate.
bool WindowPatterns::MakeFilteredPattern(std::uint32_t klass, const CellIndex& c, const std::vector<std::int64_t>& floor_a,
                                         const std::function<Window(std::uint32_t, const CellIndex&)>& extended,
                                         const AheadGeometry* ahead, WindowPattern& p) {
  if (ahead && !ahead->decided) return false;
  if (!ahead) {
    const CellIndex class_cell = ClassCell(klass);
    const std::optional<IntervalPolygon> x = planar_->Knowledge(classes_[klass].window, {c[0] - class_cell[0], c[1] - class_cell[1]});
    if (!x || !planar_->Successors(*x, *planar_successors_)) return false;
  }
  const PlanarSuccessors& s = ahead ? *ahead->successors : *planar_successors_;
  const std::vector<std::uint32_t> class_offsets = classes_[klass].offsets;  // classes_ may grow below
  const ImageSplit from = SplitOf(c);
  p.first.push_back(0);
  for (std::uint32_t u = 0; u < input_shift_.size(); ++u) {
    for (std::size_t i = 0; i < n_; ++i) {
      p.lower.push_back(s.lower[u * n_ + i] - floor_a[i]);
      p.upper.push_back(s.upper[u * n_ + i] - floor_a[i]);
    }
    for (std::uint32_t e = s.first[u]; e < s.first[u + 1]; ++e) {
      const CellIndex cell(s.met.begin() + static_cast<std::ptrdiff_t>(e * n_), s.met.begin() + static_cast<std::ptrdiff_t>((e + 1) * n_));
      std::vector<std::uint32_t>& offsets = offsets_scratch_;
      offsets.assign(class_offsets.begin(), class_offsets.end());
      offsets.push_back(OffsetId(from, u, cell));
      if (offsets.size() + 1 > memory_) offsets.erase(offsets.begin());
      p.met_class.push_back(ClassOf(offsets, [&] { return extended(u, cell); }, nullptr));
      for (std::size_t i = 0; i < n_; ++i) p.met.push_back(cell[i] - floor_a[i]);
    }
    p.first.push_back(static_cast<std::uint32_t>(p.met_class.size()));
  }
  return true;
}


}  // namespace qsc::synth
