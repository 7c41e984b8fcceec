#include "qsc/synth/abstraction/abstraction.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>

#include "qsc/synth/model/memory_budget.hpp"

namespace qsc::synth {

Abstraction::Abstraction() = default;
Abstraction::~Abstraction() = default;
Abstraction::Abstraction(Abstraction&&) noexcept = default;
Abstraction& Abstraction::operator=(Abstraction&&) noexcept = default;

void ParallelBlocks(std::uint32_t count, unsigned threads,
                    const std::function<void(unsigned, std::uint32_t, std::uint32_t)>& body) {
  threads = std::max(1u, threads);
  std::vector<std::exception_ptr> failed(threads);
  auto block = [&](unsigned t) {
    try {
      body(t, static_cast<std::uint32_t>(std::uint64_t{count} * t / threads),
           static_cast<std::uint32_t>(std::uint64_t{count} * (t + 1) / threads));
    } catch (...) {
      failed[t] = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(block, t);
  block(0);
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : failed)
    if (e) std::rethrow_exception(e);
}

AbstractionSummary Abstraction::summary() const {
  AbstractionSummary summary;
  summary.cells = cell_count();
  summary.inputs = input_count_;
  summary.transitions = transition_count_;
  summary.out_pairs = out_pair_count_;
  summary.normals = normal_count_;
  summary.arithmetic = arithmetic_;
  summary.patterned = patterned();
  summary.storage_note = storage_note_;
  summary.exact_tests = patterns_ ? patterns_->pattern_count() : pair_count();
  summary.pattern_cells = patterns_ ? patterns_->pattern_cells() : 0;
  summary.lattice_index = patterns_ ? patterns_->lattice_index() : 0;
  summary.threads = threads_;
  return summary;
}

void Abstraction::IndexPredecessors() {
  const std::uint32_t cells = grid_.size();
  predecessor_offsets_.assign(std::uint64_t{cells} + 1, 0);
  for (std::uint32_t t : targets_) ++predecessor_offsets_[t + 1];
  for (std::uint32_t c = 0; c < cells; ++c) predecessor_offsets_[c + 1] += predecessor_offsets_[c];
  predecessors_.resize(targets_.size());
  std::vector<std::uint64_t> fill(predecessor_offsets_.begin(), predecessor_offsets_.end() - 1);
  for (std::uint64_t p = 0; p + 1 < offsets_.size(); ++p)
    for (std::uint64_t i = offsets_[p]; i < offsets_[p + 1]; ++i)
      predecessors_[fill[targets_[i]]++] = static_cast<std::uint32_t>(p);
  transition_count_ = targets_.size();
  out_pair_count_ = static_cast<std::uint64_t>(std::count(out_.begin(), out_.end(), std::uint8_t{1}));
  max_successors_ = 0;
  for (std::uint64_t p = 0; p + 1 < offsets_.size(); ++p)
    max_successors_ = std::max(max_successors_, static_cast<std::uint32_t>(offsets_[p + 1] - offsets_[p]));
}

Abstraction Abstraction::FromSuccessors(Grid grid, std::uint32_t inputs,
                                        const std::vector<std::vector<std::uint32_t>>& successors,
                                        std::vector<std::uint8_t> out) {
  std::vector<std::uint64_t> offsets{0};
  std::vector<std::uint32_t> targets;
  for (const auto& list : successors) {
    targets.insert(targets.end(), list.begin(), list.end());
    offsets.push_back(targets.size());
  }
  return FromCsr(std::move(grid), inputs, std::move(offsets), std::move(targets), std::move(out));
}

Abstraction Abstraction::FromCsr(Grid grid, std::uint32_t inputs, std::vector<std::uint64_t> offsets,
                                 std::vector<std::uint32_t> targets, std::vector<std::uint8_t> out) {
  // Predecessors are stored as 32-bit pair ids.
  if (std::uint64_t{grid.size()} * inputs > std::numeric_limits<std::uint32_t>::max())
    throw std::length_error(std::to_string(std::uint64_t{grid.size()} * inputs) + " pairs exceed 32-bit pair ids");
  Abstraction abstraction;
  abstraction.grid_ = std::move(grid);
  abstraction.input_count_ = inputs;
  abstraction.offsets_ = std::move(offsets);
  abstraction.targets_ = std::move(targets);
  abstraction.out_ = std::move(out);
  abstraction.storage_note_ = "given explicitly";
  abstraction.IndexPredecessors();
  return abstraction;
}

namespace {

struct Chunk {
  std::vector<std::uint32_t> counts;  // successors per pair
  std::vector<std::uint32_t> targets;
  std::vector<std::uint8_t> out;
  std::uint64_t transitions = 0, out_pairs = 0;
  std::uint32_t max_successors = 0;
};

// Runs work(t, begin, end) over blocks of cells, reporting progress from a helper thread. A
// progress callback that throws stops the work after the blocks being worked on; the exception
// leaves OverCells.
template <class Work>
void OverCells(std::uint32_t cells, unsigned threads, const AbstractionOptions& options, Work&& work) {
  std::atomic<std::uint64_t> done{0};
  std::atomic<bool> finished{false}, stopping{false};
  std::exception_ptr stopped;
  std::thread reporter;
  if (options.progress)
    reporter = std::thread([&] {
      try {
        while (!finished) {
          std::this_thread::sleep_for(std::chrono::milliseconds(200));
          if (!finished) options.progress(done.load(), cells);
        }
      } catch (...) {
        stopped = std::current_exception();
        stopping = true;
      }
    });
  auto finish = [&] {
    finished = true;
    if (reporter.joinable()) reporter.join();
  };
  try {
    ParallelBlocks(cells, threads, [&](unsigned t, std::uint32_t begin, std::uint32_t end) {
      for (std::uint32_t block = begin; block < end && !stopping; block += 4096) {
        const std::uint32_t block_end = std::min(end, block + 4096);
        work(t, block, block_end);
        done += block_end - block;
      }
    });
  } catch (...) {
    finish();
    throw;
  }
  finish();
  if (stopped) std::rethrow_exception(stopped);
}

}  // namespace

Abstraction BuildAbstraction(const Spec& spec, const AbstractionOptions& options) {
  Abstraction abstraction;
  abstraction.grid_ = Grid(InnerCells(spec.K, spec.step, spec.offset));
  const Grid& grid = abstraction.grid_;
  const std::uint32_t inputs = static_cast<std::uint32_t>(spec.inputs.size());
  abstraction.input_count_ = inputs;

  unsigned threads = options.threads != 0 ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  threads = std::max(1u, std::min<unsigned>(threads, std::max<std::uint32_t>(1, grid.size() / 64)));
  abstraction.threads_ = threads;

  if (options.storage != Storage::kExplicit && !options.arithmetic) {
    std::string why;
    abstraction.patterns_ = SuccessorPatterns::Make(spec, grid, why);
    if (!abstraction.patterns_ && options.storage == Storage::kPatterns)
      throw std::invalid_argument("successor patterns do not apply: " + why);
    abstraction.storage_note_ = abstraction.patterns_ ? "translated patterns" : "explicit lists: " + why;
  } else {
    abstraction.storage_note_ = "explicit lists (requested)";
  }

  const std::string pairs_text = "K's " + std::to_string(grid.size()) + " cells x " + std::to_string(inputs) + " inputs";
  if (const SuccessorPatterns* patterns = abstraction.patterns_.get()) {
    CheckMemoryBudget("$.sets.K", PatternedSynthesisBytes(grid.size(), inputs), options.memory_budget,
                      "the synthesis over " + pairs_text);
    abstraction.arithmetic_ = patterns->arithmetic();
    abstraction.normal_count_ = patterns->normal_count();
    abstraction.max_successors_ = patterns->max_successors();
    // Nothing per pair is stored; one pass counts what the report quotes.
    std::vector<Chunk> counts(threads);
    OverCells(grid.size(), threads, options, [&](unsigned t, std::uint32_t begin, std::uint32_t end) {
      Chunk& chunk = counts[t];
      abstraction.ForEachCell(begin, end, [&](std::uint32_t, const Abstraction::CellView& view) {
        for (std::uint32_t u = 0; u < inputs; ++u) {
          const std::uint32_t count = view.successor_count(u);
          chunk.transitions += count;
          chunk.out_pairs += count == 0;
        }
      });
    });
    for (const Chunk& c : counts) {
      abstraction.transition_count_ += c.transitions;
      abstraction.out_pair_count_ += c.out_pairs;
    }
    return abstraction;
  }

  // At least one successor per pair, before any is computed; then the counted ones.
  const std::string stored = "stored explicitly (" + abstraction.storage_note_ + "), the synthesis over " + pairs_text;
  CheckMemoryBudget("$.sets.K", ExplicitSynthesisBytes(grid.size(), inputs, Integer(std::to_string(abstraction.pair_count()))),
                    options.memory_budget, stored);
  const ImageShape shape(spec, grid.range(), options.arithmetic);
  abstraction.arithmetic_ = shape.arithmetic();
  abstraction.normal_count_ = shape.normal_count();
  // Contiguous blocks of cells per thread keep each chunk's CSR in cell order.
  std::vector<Chunk> chunks(threads);
  OverCells(grid.size(), threads, options, [&](unsigned t, std::uint32_t begin, std::uint32_t end) {
    Chunk& chunk = chunks[t];
    for (std::uint32_t cell = begin; cell < end; ++cell)
      shape.CellSuccessors(grid.Index(cell), grid, chunk.targets, chunk.counts, chunk.out);
  });

  std::uint64_t total = 0;
  for (const Chunk& c : chunks) total += c.targets.size();
  CheckMemoryBudget("$.sets.K", ExplicitSynthesisBytes(grid.size(), inputs, Integer(std::to_string(total))),
                    options.memory_budget, stored + " with its " + std::to_string(total) + " transitions");
  abstraction.offsets_.reserve(std::uint64_t{grid.size()} * inputs + 1);
  abstraction.targets_.reserve(total);
  abstraction.out_.reserve(std::uint64_t{grid.size()} * inputs);
  abstraction.offsets_.push_back(0);
  for (Chunk& c : chunks) {
    for (std::uint32_t count : c.counts) abstraction.offsets_.push_back(abstraction.offsets_.back() + count);
    abstraction.targets_.insert(abstraction.targets_.end(), c.targets.begin(), c.targets.end());
    abstraction.out_.insert(abstraction.out_.end(), c.out.begin(), c.out.end());
    c = Chunk{};
  }
  abstraction.IndexPredecessors();
  return abstraction;
}

}  // namespace qsc::synth
