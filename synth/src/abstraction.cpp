#include "qsc/synth/abstraction.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>

namespace qsc::synth {

std::uint64_t Abstraction::out_pair_count() const {
  return static_cast<std::uint64_t>(std::count(out_.begin(), out_.end(), std::uint8_t{1}));
}

Abstraction Abstraction::FromSuccessors(Grid grid, std::uint32_t inputs,
                                        const std::vector<std::vector<std::uint32_t>>& successors,
                                        std::vector<std::uint8_t> out) {
  Abstraction abstraction;
  abstraction.grid_ = std::move(grid);
  abstraction.input_count_ = inputs;
  abstraction.out_ = std::move(out);
  abstraction.offsets_.push_back(0);
  for (const auto& list : successors) {
    abstraction.targets_.insert(abstraction.targets_.end(), list.begin(), list.end());
    abstraction.offsets_.push_back(abstraction.targets_.size());
  }
  return abstraction;
}

namespace {

struct Chunk {
  std::vector<std::uint32_t> counts;  // successors per pair
  std::vector<std::uint32_t> targets;
  std::vector<std::uint8_t> out;
};

}  // namespace

Abstraction BuildAbstraction(const Spec& spec, const AbstractionOptions& options) {
  Abstraction abstraction;
  abstraction.grid_ = Grid(InnerCells(spec.K, spec.step, spec.offset));
  const Grid& grid = abstraction.grid_;
  const ImageShape shape(spec, grid.range(), options.arithmetic);
  abstraction.arithmetic_ = shape.arithmetic();
  abstraction.normal_count_ = shape.normal_count();
  const std::uint32_t inputs = static_cast<std::uint32_t>(spec.inputs.size());
  abstraction.input_count_ = inputs;

  unsigned threads = options.threads != 0 ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  threads = std::max(1u, std::min<unsigned>(threads, std::max<std::uint32_t>(1, grid.size() / 64)));
  abstraction.threads_ = threads;

  // Contiguous blocks of cells per thread keep each chunk's CSR in cell order.
  std::vector<Chunk> chunks(threads);
  std::atomic<std::uint64_t> done{0};
  auto work = [&](unsigned t) {
    const std::uint32_t begin = static_cast<std::uint32_t>(std::uint64_t{grid.size()} * t / threads);
    const std::uint32_t end = static_cast<std::uint32_t>(std::uint64_t{grid.size()} * (t + 1) / threads);
    Chunk& chunk = chunks[t];
    chunk.counts.reserve(std::uint64_t{end - begin} * inputs);
    chunk.out.reserve(std::uint64_t{end - begin} * inputs);
    for (std::uint32_t cell = begin; cell < end; ++cell) {
      shape.CellSuccessors(grid.Index(cell), grid, chunk.targets, chunk.counts, chunk.out);
      if ((cell & 1023) == 1023) done += 1024;
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(work, t);
  if (options.progress) {
    std::atomic<bool> finished{false};
    std::thread reporter([&] {
      while (!finished) {
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
        if (!finished) options.progress(done.load(), grid.size());
      }
    });
    work(0);
    for (std::thread& t : pool) t.join();
    finished = true;
    reporter.join();
  } else {
    work(0);
    for (std::thread& t : pool) t.join();
  }

  std::uint64_t total = 0;
  for (const Chunk& c : chunks) total += c.targets.size();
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
  return abstraction;
}

}  // namespace qsc::synth
