// Micro-benchmarks of the hot kernels on the shipped benchmark problems (specs/bench):
// the exact per-cell test, successor patterns (forward and predecessor queries), the fixed
// points and the certificate. Run: build/benchmarks/qsc_kernels_benchmark.

#include <benchmark/benchmark.h>

#include <string>

#include "qsc/synth/abstraction/abstraction.hpp"
#include "qsc/synth/abstraction/image_shape.hpp"
#include "qsc/synth/certificate/certify.hpp"
#include "qsc/synth/games/controller.hpp"
#include "qsc/synth/games/fixpoint.hpp"
#include "qsc/synth/pipeline/synthesis.hpp"

namespace qsc::synth {
namespace {

const Spec& Problem(int index) {
  static const Spec problems[] = {ReadSpec(QSC_SOURCE_DIR "/specs/bench/P1.json"),
                                  ReadSpec(QSC_SOURCE_DIR "/specs/bench/P2.json"),
                                  ReadSpec(QSC_SOURCE_DIR "/specs/bench/P3.json")};
  return problems[index];
}

const Abstraction& Patterned(int index) {
  static Abstraction built[3];
  static bool ready[3] = {false, false, false};
  if (!ready[index]) {
    built[index] = BuildAbstraction(Problem(index));
    ready[index] = true;
  }
  return built[index];
}

// The exact separating-axis test for every input of one cell (the explicit storage's kernel).
void ExactCellSuccessors(benchmark::State& state) {
  const Spec& spec = Problem(static_cast<int>(state.range(0)));
  const Grid grid(InnerCells(spec.K, spec.step, spec.offset));
  const ImageShape shape(spec, grid.range());
  std::vector<std::uint32_t> targets, counts;
  std::vector<std::uint8_t> out;
  std::uint32_t cell = grid.size() / 2;
  for (auto _ : state) {
    targets.clear();
    counts.clear();
    out.clear();
    shape.CellSuccessors(grid.Index(cell), grid, targets, counts, out);
    benchmark::DoNotOptimize(targets.data());
    cell = (cell + 7919) % grid.size();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(spec.inputs.size()));
}
BENCHMARK(ExactCellSuccessors)->DenseRange(0, 2);

// Successors of every input of one cell from the translated patterns.
void PatternCellSuccessors(benchmark::State& state) {
  const Abstraction& a = Patterned(static_cast<int>(state.range(0)));
  std::uint32_t cell = a.cell_count() / 2;
  std::uint64_t sum = 0;
  for (auto _ : state) {
    const Abstraction::CellView view = a.cell(cell);
    for (std::uint32_t u = 0; u < a.input_count(); ++u) view.ForEachSuccessor(u, [&](std::uint32_t t) { sum += t; });
    benchmark::DoNotOptimize(sum);
    cell = (cell + 7919) % a.cell_count();
  }
  state.SetItemsProcessed(state.iterations() * a.input_count());
}
BENCHMARK(PatternCellSuccessors)->DenseRange(0, 2);

// Predecessor pairs of one cell by lattice inversion.
void PatternPredecessors(benchmark::State& state) {
  const Abstraction& a = Patterned(static_cast<int>(state.range(0)));
  std::uint32_t cell = a.cell_count() / 2;
  std::uint64_t found = 0;
  for (auto _ : state) {
    a.ForEachPredecessor(cell, [&](std::uint32_t c, std::uint32_t u) { found += c + u; });
    benchmark::DoNotOptimize(found);
    cell = (cell + 7919) % a.cell_count();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(PatternPredecessors)->DenseRange(0, 2);

// The attractor of the invariant set (the largest part of the fixed-point stage).
void AttractorOfTheInvariantSet(benchmark::State& state) {
  const int index = static_cast<int>(state.range(0));
  const Abstraction& a = Patterned(index);
  const Spec& spec = Problem(index);
  const CellSet invariant = GreatestControlledInvariant(
      a, CellsOf(a.grid(), InnerCells(spec.H, spec.step, spec.offset)), CellSet(a.cell_count(), 0));
  for (auto _ : state) benchmark::DoNotOptimize(AttractorRanks(a, invariant).data());
}
BENCHMARK(AttractorOfTheInvariantSet)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// The whole fixed-point stage (invariant set, attractor, persistence rounds).
void SolvePracticalStability(benchmark::State& state) {
  const int index = static_cast<int>(state.range(0));
  const Abstraction& a = Patterned(index);
  const Spec& spec = Problem(index);
  const CellSet h = CellsOf(a.grid(), InnerCells(spec.H, spec.step, spec.offset));
  for (auto _ : state) benchmark::DoNotOptimize(Solve(a, h, spec.objective).basin.data());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(a.transition_count()));
}
BENCHMARK(SolvePracticalStability)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// The independent certificate of the synthesized table.
void CertifyTable(benchmark::State& state) {
  const int index = static_cast<int>(state.range(0));
  const Spec& spec = Problem(index);
  SynthesisOptions options;
  options.certify = false;
  const SynthesisResult result = Synthesize(spec, options);
  for (auto _ : state) benchmark::DoNotOptimize(Certify(spec, result.table).ok);
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(result.table.size()));
}
BENCHMARK(CertifyTable)->Arg(0)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace qsc::synth

BENCHMARK_MAIN();
