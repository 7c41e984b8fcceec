#include "qsc/synth/abstraction/successor_patterns.hpp"

#include <algorithm>
#include <bit>
#include <limits>
#include <stdexcept>

namespace qsc::synth {
namespace {

// Beyond these setup would dominate, or the predecessor entries (4n + 2 words per pattern cell,
// with set-up temporaries under 700 MB at this cap) would stop being small.
constexpr std::uint64_t kMaxPatterns = 1u << 21;
constexpr std::uint64_t kMaxPatternCells = 1u << 21;
const Integer kSafe = Integer(1) << 60;  // every int64 value below, with headroom for sums

std::int64_t Small(const Integer& value) { return value.get_si(); }

}  // namespace

std::unique_ptr<SuccessorPatterns> SuccessorPatterns::Make(const Spec& spec, const Grid& k_grid, std::string& why) {
  const std::size_t n = spec.n();
  const CellRange& k = k_grid.range();
  std::unique_ptr<SuccessorPatterns> p(new SuccessorPatterns());
  p->n_ = n;
  p->inputs_ = static_cast<std::uint32_t>(spec.inputs.size());
  if (k_grid.size() == 0) {
    why = "K has no cells";
    return nullptr;
  }

  // Ã in grid units, the periods d_j and the integer translation matrix M = Ã·diag(d).
  RationalMatrix grid_a(n, RationalVector(n));
  Integer classes = 1;
  std::vector<IntegerVector> m(n, IntegerVector(n));
  for (std::size_t j = 0; j < n; ++j) {
    RationalVector column(n);
    for (std::size_t i = 0; i < n; ++i) column[i] = grid_a[i][j] = spec.A[i][j] * spec.step[j] / spec.step[i];
    const Integer period = CommonDenominator(column);
    const std::int64_t extent = k_grid.extent(j);
    if (period > Integer(static_cast<long>(kMaxPatterns))) {
      why = "column " + std::to_string(j) + " of A in grid units has denominator " + period.get_str();
      return nullptr;
    }
    p->period_[j] = Small(period);
    p->classes_per_axis_[j] = std::min<std::int64_t>(p->period_[j], extent);
    classes *= Integer(static_cast<long>(p->classes_per_axis_[j]));
    for (std::size_t i = 0; i < n; ++i) m[i][j] = Integer(grid_a[i][j] * period);
    p->k_lower_[j] = k.lower[j];
    p->k_upper_[j] = k.upper[j];
  }
  std::uint64_t stride = 1;
  for (std::size_t i = n; i-- > 0;) {
    p->stride_[i] = static_cast<std::uint32_t>(stride);
    stride *= static_cast<std::uint64_t>(k_grid.extent(i));
  }
  if (classes * Integer(p->inputs_) > Integer(static_cast<long>(kMaxPatterns))) {
    why = classes.get_str() + " residue classes x " + std::to_string(p->inputs_) + " inputs";
    return nullptr;
  }
  const Integer det = Determinant(m);
  if (det == 0) {
    why = "A is singular";
    return nullptr;
  }
  const Integer index = abs(det);
  if (index > Integer(1 << 30)) {
    why = "lattice index " + index.get_str();
    return nullptr;
  }
  p->lattice_index_ = index.get_ui();
  p->sign_ = det < 0 ? -1 : 1;
  Integer largest_matrix_entry = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) {
      // adj(M)_ij = (−1)^(i+j) det(M without row j and column i).
      std::vector<IntegerVector> minor;
      for (std::size_t r = 0; r < n; ++r) {
        if (r == j) continue;
        IntegerVector row;
        for (std::size_t c = 0; c < n; ++c)
          if (c != i) row.push_back(m[r][c]);
        minor.push_back(std::move(row));
      }
      const Integer cofactor = ((i + j) % 2 == 0 ? 1 : -1) * Determinant(std::move(minor));
      largest_matrix_entry = std::max({largest_matrix_entry, Integer(abs(cofactor)), Integer(abs(m[i][j]))});
      p->adjugate_[i * n + j] = Small(cofactor);
      p->translation_[i * n + j] = Small(m[i][j]);
    }

  // A range holding K and every image of a K cell, so that the exact test's integer bound covers
  // the representatives' whole images. In grid units (cells): |image coordinate| <=
  // Σ|Ã_ij|(|k_j| + 1/2) + (|b_i| + w_i)/Δ_i, where b and w are state-space quantities.
  CellRange image_range = k;
  for (std::size_t i = 0; i < n; ++i) {
    Rational reach = 2;
    for (std::size_t j = 0; j < n; ++j)
      reach += abs(grid_a[i][j]) * (std::max(std::abs(k.lower[j]), std::abs(k.upper[j])) + Rational(1, 2));
    Rational a_offset = 0;
    for (std::size_t j = 0; j < n; ++j) a_offset += spec.A[i][j] * spec.offset[j];
    Rational centre = a_offset - spec.offset[i], half_w = 0;
    if (spec.disturbance) {
      centre += (spec.disturbance->lower[i] + spec.disturbance->upper[i]) / 2;
      half_w = (spec.disturbance->upper[i] - spec.disturbance->lower[i]) / 2;
    }
    Rational largest_bu = 0;
    for (const RationalVector& u : spec.inputs) {
      Rational bu = centre;
      for (std::size_t l = 0; l < u.size(); ++l) bu += spec.B[i][l] * u[l];
      largest_bu = std::max(largest_bu, Rational(abs(bu)));
    }
    const Integer bound = Ceil(reach + (largest_bu + half_w) / spec.step[i]);
    if (bound > kSafe / Integer(1 << 8)) {
      why = "images reach beyond 2^52 cells";
      return nullptr;
    }
    image_range.lower[i] = std::min(image_range.lower[i], -Small(bound));
    image_range.upper[i] = std::max(image_range.upper[i], Small(bound));
  }
  // Bounds on the predecessor arithmetic: adj(M)·cell and the id formula over the image range.
  Integer coordinate = 0;
  for (std::size_t i = 0; i < n; ++i)
    coordinate = std::max({coordinate, Integer(std::abs(image_range.lower[i])), Integer(std::abs(image_range.upper[i]))});
  if (Integer(static_cast<long>(n)) * largest_matrix_entry * coordinate * 4 > kSafe ||
      Integer(static_cast<long>(n)) * coordinate * Integer(static_cast<unsigned long>(stride)) * 4 > kSafe) {
    why = "translation arithmetic beyond 64 bits";
    return nullptr;
  }
  const ImageShape shape(spec, image_range);
  p->arithmetic_ = shape.arithmetic();
  p->normal_count_ = shape.normal_count();

  Integer key_space = 1;
  for (std::size_t i = 0; i < n; ++i) key_space *= index;
  if (key_space >= Integer(1) << 63) {
    why = "lattice index " + index.get_str() + " in " + std::to_string(n) + " dimensions";
    return nullptr;
  }

  const std::uint64_t class_count = classes.get_ui();
  p->begin_.reserve(class_count * p->inputs_ + 1);
  p->begin_.push_back(0);
  p->representative_.reserve(class_count * n);
  std::vector<std::int64_t> cells, all_cells;
  CellIndex rep(n);
  for (std::uint64_t c = 0; c < class_count; ++c) {
    std::uint64_t rest = c;
    for (std::size_t i = n; i-- > 0;) {
      rep[i] = k.lower[i] + static_cast<std::int64_t>(rest % static_cast<std::uint64_t>(p->classes_per_axis_[i]));
      rest /= static_cast<std::uint64_t>(p->classes_per_axis_[i]);
    }
    p->representative_.insert(p->representative_.end(), rep.begin(), rep.end());
    for (std::uint32_t u = 0; u < p->inputs_; ++u) {
      cells.clear();
      try {
        shape.LatticeSuccessors(rep, u, cells);
      } catch (const std::logic_error& e) {  // a bound that does not hold: never decide beyond it
        why = e.what();
        return nullptr;
      }
      const std::size_t count = cells.size() / n;
      if (count == 0) {  // an image always meets some cell
        why = "empty image pattern";
        return nullptr;
      }
      if (p->ids_.size() + count > kMaxPatternCells) {
        why = "more than " + std::to_string(kMaxPatternCells) + " pattern cells";
        return nullptr;
      }
      std::vector<std::int64_t> lower(n, std::numeric_limits<std::int64_t>::max()),
          upper(n, std::numeric_limits<std::int64_t>::min());
      for (std::size_t s = 0; s < count; ++s) {
        std::int64_t id = 0;
        for (std::size_t i = 0; i < n; ++i) {
          const std::int64_t x = cells[s * n + i];
          lower[i] = std::min(lower[i], x);
          upper[i] = std::max(upper[i], x);
          id += (x - k.lower[i]) * static_cast<std::int64_t>(p->stride_[i]);
        }
        p->ids_.push_back(id);
      }
      all_cells.insert(all_cells.end(), cells.begin(), cells.end());
      p->box_.insert(p->box_.end(), lower.begin(), lower.end());
      p->box_.insert(p->box_.end(), upper.begin(), upper.end());
      p->max_successors_ = std::max(p->max_successors_, static_cast<std::uint32_t>(count));
      p->begin_.push_back(static_cast<std::uint32_t>(p->ids_.size()));
    }
  }

  // Predecessor entries grouped by residue class modulo M·Zⁿ, keyed by adj(M)·s mod |det M|.
  const std::uint32_t entries = static_cast<std::uint32_t>(p->ids_.size());
  const auto lattice_index = static_cast<std::int64_t>(p->lattice_index_);
  std::vector<std::uint64_t> key(entries);
  std::vector<std::int64_t> adjugate_cell(std::size_t{entries} * n);
  for (std::uint32_t e = 0; e < entries; ++e) {
    std::uint64_t residue_key = 0;
    for (std::size_t i = 0; i < n; ++i) {
      std::int64_t sum = 0;
      for (std::size_t l = 0; l < n; ++l) sum += p->adjugate_[i * n + l] * all_cells[e * n + l];
      adjugate_cell[e * n + i] = sum;
      const std::int64_t residue = ((sum % lattice_index) + lattice_index) % lattice_index;
      residue_key = residue_key * p->lattice_index_ + static_cast<std::uint64_t>(residue);
    }
    key[e] = residue_key;
  }
  std::vector<std::uint32_t> pattern_of(entries), order;
  for (std::uint32_t pattern = 0; pattern + 1 < p->begin_.size(); ++pattern)
    std::fill(pattern_of.begin() + p->begin_[pattern], pattern_of.begin() + p->begin_[pattern + 1], pattern);
  // A pattern wider than K along some axis leaves K from every source: no predecessor entries.
  auto fits_k = [&](std::uint32_t pattern) {
    const std::int64_t* box = &p->box_[std::size_t{pattern} * 2 * n];
    for (std::size_t i = 0; i < n; ++i)
      if (box[n + i] - box[i] > k.upper[i] - k.lower[i]) return false;
    return true;
  };
  order.clear();
  for (std::uint32_t e = 0; e < entries; ++e)
    if (fits_k(pattern_of[e])) order.push_back(e);
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return key[a] != key[b] ? key[a] < key[b] : pattern_of[a] % p->inputs_ < pattern_of[b] % p->inputs_;
  });
  const auto kept = static_cast<std::uint32_t>(order.size());
  p->entry_data_.reserve(std::size_t{kept} * 4 * n);
  p->entry_offset_.reserve(kept);
  p->entry_input_.reserve(kept);
  for (std::size_t i = 0; i < n; ++i) p->period_stride_[i] = p->period_[i] * static_cast<std::int64_t>(p->stride_[i]);
  // adj(M)·s = |det M|·p + r with r the group's residue. For a target j of the group with
  // adj(M)·j = |det M|·q + r, the multiple is m = sign(det M)·(q − p): range tests on q and an id
  // offset, no division per entry.
  auto floor_quotient = [&](std::int64_t x) {
    const std::int64_t residue = ((x % lattice_index) + lattice_index) % lattice_index;
    return (x - residue) / lattice_index;
  };
  for (std::uint32_t at = 0; at < kept; ++at) {
    const std::uint32_t e = order[at];
    if (at == 0 || key[e] != key[order[at - 1]]) {
      p->group_begin_.push_back(at);
      for (std::size_t i = 0; i < n; ++i)
        p->group_interior_.insert(p->group_interior_.end(), {std::numeric_limits<std::int64_t>::min(),
                                                             std::numeric_limits<std::int64_t>::max(),
                                                             std::numeric_limits<std::int64_t>::min(),
                                                             std::numeric_limits<std::int64_t>::max()});
    }
    std::int64_t* box_of_group = &p->group_interior_[p->group_interior_.size() - 4 * n];
    const std::uint32_t pattern = pattern_of[e];
    const std::int64_t* rep_cell = &p->representative_[(pattern / p->inputs_) * n];
    const std::int64_t* box = &p->box_[std::size_t{pattern} * 2 * n];
    std::uint64_t offset = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const std::int64_t s = all_cells[e * n + i];
      // Target j = s + shift; the pair stays in K iff box + shift lies in K, i.e. j lies in
      // [K.lower − box.lower + s, K.upper − box.upper + s] (a range of non-negative width).
      const std::int64_t lowest_target = k.lower[i] - box[i] + s;
      const std::int64_t target_range = (k.upper[i] - k.lower[i]) - (box[n + i] - box[i]);
      // The source representative + d∘m stays in K iff 0 <= m <= largest_multiple.
      const std::int64_t largest_multiple = (k.upper[i] - rep_cell[i]) / p->period_[i];
      const std::int64_t quotient = floor_quotient(adjugate_cell[e * n + i]);
      const std::int64_t lowest_q = p->sign_ > 0 ? quotient : quotient - largest_multiple;
      p->entry_data_.insert(p->entry_data_.end(), {lowest_target, target_range, lowest_q, largest_multiple});
      box_of_group[4 * i] = std::max(box_of_group[4 * i], lowest_target);
      box_of_group[4 * i + 1] = std::min(box_of_group[4 * i + 1], lowest_target + target_range);
      box_of_group[4 * i + 2] = std::max(box_of_group[4 * i + 2], lowest_q);
      box_of_group[4 * i + 3] = std::min(box_of_group[4 * i + 3], lowest_q + largest_multiple);
      offset += static_cast<std::uint64_t>(rep_cell[i] - k.lower[i]) * p->stride_[i] -
                static_cast<std::uint64_t>(p->sign_ * quotient) * static_cast<std::uint64_t>(p->period_stride_[i]);
    }
    p->entry_offset_.push_back(offset);
    p->entry_input_.push_back(pattern % p->inputs_);
  }
  p->group_begin_.push_back(kept);
  const std::size_t groups = p->group_begin_.size() - 1;
  std::size_t slots = 2;
  while (slots < 2 * groups) slots *= 2;
  p->group_shift_ = 64 - static_cast<unsigned>(std::countr_zero(slots));
  p->group_key_.assign(slots, kNoKey);
  p->group_of_key_.assign(slots, kNoGroup);
  for (std::uint32_t g = 0; g < groups; ++g) {
    const std::uint64_t group_key = key[order[p->group_begin_[g]]];
    std::size_t slot = p->KeySlot(group_key);
    while (p->group_key_[slot] != kNoKey) slot = (slot + 1) & (slots - 1);
    p->group_key_[slot] = group_key;
    p->group_of_key_[slot] = g;
  }
  return p;
}

SuccessorPatterns::Context SuccessorPatterns::ContextOf(std::uint32_t cell) const { return Cursor(*this, cell).context(); }

// Dividing by min(period, extent) gives the same class and multiple as dividing by the period, as
// coordinates stay below the extent; 32-bit divisions suffice.
SuccessorPatterns::Cursor::Cursor(const SuccessorPatterns& patterns, std::uint32_t cell) : p_(&patterns) {
  std::uint32_t rest = cell;
  for (std::size_t i = 0; i < p_->n_; ++i) {
    const std::uint32_t from_lower = rest / p_->stride_[i];
    rest %= p_->stride_[i];
    const auto classes = static_cast<std::uint32_t>(p_->classes_per_axis_[i]);
    from_lower_[i] = from_lower;
    digit_[i] = from_lower % classes;
    multiple_[i] = from_lower / classes;
  }
  Refresh();
}

void SuccessorPatterns::Cursor::Next() {
  for (std::size_t i = p_->n_; i-- > 0;) {
    if (++from_lower_[i] <= p_->k_upper_[i] - p_->k_lower_[i] || i == 0) {
      if (++digit_[i] == p_->classes_per_axis_[i]) {
        digit_[i] = 0;
        ++multiple_[i];
      }
      break;
    }
    from_lower_[i] = digit_[i] = multiple_[i] = 0;  // carry into the axis before
  }
  Refresh();
}

void SuccessorPatterns::Cursor::Refresh() {
  const std::size_t n = p_->n_;
  std::uint32_t cls = 0;
  for (std::size_t i = 0; i < n; ++i)
    cls = cls * static_cast<std::uint32_t>(p_->classes_per_axis_[i]) + static_cast<std::uint32_t>(digit_[i]);
  context_.pattern_row = cls * p_->inputs_;
  context_.id_shift = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::int64_t t = 0;
    for (std::size_t j = 0; j < n; ++j) t += p_->translation_[i * n + j] * multiple_[j];
    context_.shift[i] = t;
    context_.id_shift += t * static_cast<std::int64_t>(p_->stride_[i]);
  }
}

}  // namespace qsc::synth
