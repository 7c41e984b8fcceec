#pragma once
// What both memoryless certificates (certify.cpp on one process, distributed_certify.cpp over
// ranks) decide per table entry: the entry's translation q and residue, the cells its image
// meets as offsets from q (decided once per distinct residue), and lookups of entries by cell.

#include <array>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <unordered_map>
#include <vector>

#include "meeting_condition.hpp"
#include "qsc/runtime/tables/table.hpp"
#include "qsc/synth/certificate/certify.hpp"
#include "qsc/synth/model/progress.hpp"
#include "table_checks.hpp"

namespace qsc::synth::certificate {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

// The entry of a cell: a dense slot per cell of the table's bounding box when that is affordable,
// else a binary search. Row-major strides let an offset δ move a slot by Σ δ_i·stride_i.
class EntryLookup {
 public:
  explicit EntryLookup(const runtime::ControllerTable& table) : table_(table), box_(table.Bounds()) {
    const std::size_t n = table.step.size(), count = table.size();
    if (box_.cells <= (std::uint64_t{1} << 28) && box_.cells <= 16 * std::uint64_t{count} + 1024) {
      slot_.assign(box_.cells, kNone);
      for (std::size_t e = 0; e < count; ++e) slot_[box_.Id(table.cell(e))] = static_cast<std::uint32_t>(e);
    }
    stride_.assign(n, 1);
    for (std::size_t i = n; i-- > 1;) stride_[i - 1] = stride_[i] * static_cast<std::int64_t>(box_.extent(i));
  }

  std::uint32_t Find(const std::int64_t* cell) const {
    const std::span<const std::int64_t> probe(cell, table_.step.size());
    if (!slot_.empty()) return box_.Contains(probe) ? slot_[box_.Id(probe)] : kNone;
    const std::size_t entry = table_.Find(probe);
    return entry == runtime::ControllerTable::kNotFound ? kNone : static_cast<std::uint32_t>(entry);
  }
  bool dense() const { return !slot_.empty(); }
  const runtime::CellBox& box() const { return box_; }
  std::int64_t stride(std::size_t axis) const { return stride_[axis]; }
  std::uint32_t Slot(std::uint64_t id) const { return slot_[id]; }
  void Release() { slot_ = {}; }

 private:
  const runtime::ControllerTable& table_;
  runtime::CellBox box_;
  std::vector<std::uint32_t> slot_;
  std::vector<std::int64_t> stride_;
};

template <class Int>
Int FloorDivide(Int a, Int b) {  // b > 0
  Int q = a / b;
  return q * b > a ? q - 1 : q;
}

// z = D(Ã·k + b_u) = D·q + ρ for an entry: in 64-bit integers when a bound over K allows it
// (every shipped problem), else in GMP integers (full-precision data: D reaches 10^18 and more).
class EntryTranslator {
 public:
  EntryTranslator(const meeting::Translation& translation, std::size_t inputs, const CellRanges& ranges)
      : translation_(translation), n_(translation.n()) {
    const Integer& d = translation.denominator();
    Integer largest_k = 0, bound = 0;
    for (std::size_t i = 0; i < n_; ++i)
      largest_k = std::max({largest_k, Integer(std::abs(ranges.k_lo[i])), Integer(std::abs(ranges.k_hi[i]))});
    for (std::size_t i = 0; i < n_; ++i) {
      Integer row = 0;
      for (std::size_t j = 0; j < n_; ++j) row += abs(translation.ScaledA(i, j)) * largest_k;
      for (std::size_t u = 0; u < inputs; ++u) bound = std::max(bound, Integer(row + abs(translation.ScaledB(u, i))));
    }
    narrow_ = bound < Integer(1) << 62 && d < Integer(1) << 62;
    if (!narrow_) return;
    d_ = d.get_si();
    for (std::size_t i = 0; i < n_; ++i)
      for (std::size_t j = 0; j < n_; ++j) scaled_a_.push_back(translation.ScaledA(i, j).get_si());
    for (std::size_t u = 0; u < inputs; ++u)
      for (std::size_t i = 0; i < n_; ++i) scaled_b_.push_back(translation.ScaledB(u, i).get_si());
  }

  bool narrow() const { return narrow_; }

  // q of the entry (false when q lies beyond 64-bit cell indices); its residue is kept for Intern.
  bool Translate(std::span<const std::int64_t> cell, std::size_t input, std::vector<std::int64_t>& q) {
    if (narrow_) {
      for (std::size_t i = 0; i < n_; ++i) {
        std::int64_t z = scaled_b_[input * n_ + i];
        for (std::size_t j = 0; j < n_; ++j) z += scaled_a_[i * n_ + j] * cell[j];
        q[i] = FloorDivide(z, d_);
        narrow_rho_[i] = z - q[i] * d_;
      }
      return true;
    }
    wide_rho_.resize(n_);
    for (std::size_t i = 0; i < n_; ++i) {
      z_ = translation_.ScaledB(input, i);
      for (std::size_t j = 0; j < n_; ++j) z_ += translation_.ScaledA(i, j) * Integer(static_cast<long>(cell[j]));
      mpz_fdiv_qr(quotient_.get_mpz_t(), wide_rho_[i].get_mpz_t(), z_.get_mpz_t(), translation_.denominator().get_mpz_t());
      if (abs(quotient_) >= Integer(1) << 62) return false;
      q[i] = quotient_.get_si();
    }
    return true;
  }

  // The number of the last translated residue; `fresh` when it had not been seen.
  std::uint32_t Intern(bool& fresh) {
    const std::uint32_t next = static_cast<std::uint32_t>(narrow_index_.size() + wide_index_.size());
    if (narrow_) {
      auto [it, inserted] = narrow_index_.try_emplace(narrow_rho_, next);
      fresh = inserted;
      return it->second;
    }
    auto [it, inserted] = wide_index_.try_emplace(wide_rho_, next);
    fresh = inserted;
    return it->second;
  }

  IntegerVector Residue() const {
    if (!narrow_) return wide_rho_;
    IntegerVector rho;
    for (std::size_t i = 0; i < n_; ++i) rho.emplace_back(static_cast<long>(narrow_rho_[i]));
    return rho;
  }

  void ReleaseIndex() {
    narrow_index_ = {};
    wide_index_ = {};
  }

 private:
  using NarrowResidue = std::array<std::int64_t, kMaxDimension>;
  struct NarrowHash {
    std::size_t operator()(const NarrowResidue& r) const {
      std::uint64_t h = 0x9E3779B97F4A7C15ull;
      for (std::int64_t x : r) h = (h ^ static_cast<std::uint64_t>(x)) * 0x100000001B3ull;
      return static_cast<std::size_t>(h ^ (h >> 29));
    }
  };

  const meeting::Translation& translation_;
  std::size_t n_;
  bool narrow_ = false;
  std::int64_t d_ = 1;
  std::vector<std::int64_t> scaled_a_, scaled_b_;
  NarrowResidue narrow_rho_{};
  IntegerVector wide_rho_;
  Integer z_, quotient_;
  std::unordered_map<NarrowResidue, std::uint32_t, NarrowHash> narrow_index_;
  std::map<IntegerVector, std::uint32_t> wide_index_;
};

// The successor offsets of every entry: per distinct residue, the met δ's (n per cell) with
// their slot shifts and bounds; per entry, its residue's number.
struct SuccessorDecisions {
  struct Decided {
    std::uint64_t begin = 0, end = 0;  // into `met` (n per cell) and `met_shift`
    std::size_t candidates = 0;
    std::vector<std::int64_t> low, high;  // bounds of the δ's per axis
  };
  std::vector<Decided> decided;
  std::vector<std::int64_t> met, met_shift;
  std::vector<std::uint32_t> decision;  // per entry; kNone: no input (reach, in H)
  std::vector<std::uint8_t> in_h;
  std::uint64_t graph_edges = 0;
};

// Pass 1: validates the entries' inputs and decides each residue once. For reach, the run is
// over once in H: edges out of H cells are checked but not part of the closed loop.
Check DecideSuccessors(const Spec& spec, const runtime::ControllerTable& table, const CellRanges& ranges,
                       const meeting::Translation& translation, const EntryLookup& lookup,
                       EntryTranslator& translator, SuccessorDecisions& out, Certificate& result,
                       const StepProgress& progress);

// Coverage of the J cells in [lo, hi] (J's outer cells, or a slab of them), counted into
// result.j_cells and j_cells_uncovered; the first uncovered one in row-major order.
void CountJCoverage(const std::vector<std::int64_t>& lo, const std::vector<std::int64_t>& hi,
                    const EntryLookup& lookup, Certificate& result,
                    std::optional<std::vector<std::int64_t>>& first_uncovered);

}  // namespace qsc::synth::certificate
