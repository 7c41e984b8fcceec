#pragma once
/// The whole pipeline on one spec: abstraction, fixed points, controller, certificate.

#include <functional>
#include <optional>
#include <string>

#include "qsc/runtime/simulation/system.hpp"
#include "qsc/runtime/tables/memory_table.hpp"
#include "qsc/runtime/tables/table.hpp"
#include "qsc/synth/abstraction/abstraction.hpp"
#include "qsc/synth/certificate/certify.hpp"
#include "qsc/synth/games/controller.hpp"
#include "qsc/synth/games/fixpoint.hpp"
#include "qsc/synth/memory/window_abstraction.hpp"
#include "qsc/synth/model/spec.hpp"
#include "qsc/synth/ranks/rank_exchange.hpp"
#include "qsc/synth/theory/theory.hpp"

namespace qsc::synth {

enum class Method {
  kMaximal,   // the engine's controller on the maximal basin
  kRounding,  // the theory's explicit rounding controller, judged on the abstraction
};

struct SynthesisOptions {
  AbstractionOptions abstraction;
  /// Output words of this many cells instead of the spec's synthesis.memory.
  std::optional<unsigned> memory;
  Method method = Method::kMaximal;
  bool certify = true;
  /// false: once the table is built (it holds the chosen inputs and steps), release the
  /// abstraction (its summary stays) and the per-cell ranks, layers and choices before the
  /// certificate runs, to lower the peak memory.
  bool keep_engine_arrays = true;
  /// Phase names ("abstraction", ...) as they start, for a progress line.
  std::function<void(const std::string&)> phase;
  /// The steps of the fixed points and of the certificate, as Solve and Certify report them.
  StepProgress step_progress;
};

struct SetCounts {
  std::uint64_t k_cells = 0, h_cells = 0, j_cells = 0;
  std::uint64_t j_cells_outside_k = 0;  // J cells that are not K cells (never in the basin)
  std::uint64_t j_cells_outside_basin = 0;
  std::uint64_t j_cells_outside_table = 0;  // J cells without an entry in the emitted table
  std::optional<CellIndex> first_j_cell_outside_table;
};

/// A basin in numbers: its cells, those without a step bound, the largest bound.
struct BasinSummary {
  std::uint64_t cells = 0, unbounded = 0;
  std::uint32_t max_steps = 0;
};

BasinSummary Summarize(const CellSet& basin, const ControllerChoice& choice);

/// What a memory-L synthesis found, in nodes (windows) and cells.
struct MemorySummary {
  std::uint64_t nodes = 0, safe_nodes = 0, invariant_nodes = 0, basin_nodes = 0;
  std::uint64_t window_classes = 0;  // node = (current cell, window class)
  std::uint64_t patterns = 0;        // (class, residue) successor structures computed
  std::optional<std::uint64_t> filtered_patterns;  // of them, decided in interval arithmetic (one process)
  std::uint64_t invariant_cells = 0;    // distinct current cells of invariant nodes
  std::uint64_t basin_start_cells = 0;  // K cells whose start node is in the basin
  std::uint64_t memoryless_basin_cells = 0;  // the memory-1 basin, for comparison
  /// Per K cell (grid id): its start node in the basin; in the memory-1 basin.
  CellSet memory_basin, memoryless_basin;
  /// Machine table nodes for the knowledge figure: per window class of L cells with a basin node,
  /// the one whose current cell's centre is nearest the origin (then the first), in node order;
  /// of at most kKnowledgeClasses classes, those with the nearest such nodes.
  std::vector<std::uint32_t> knowledge_nodes;
  /// K cells by basin: at memory L and at memory 1, at memory L only, at memory 1 only.
  std::uint64_t start_cells_memoryless_too = 0, start_cells_only_with_memory = 0, start_cells_only_memoryless = 0;
};

struct SynthesisResult {
  unsigned memory = 1;
  /// The threads the synthesis was asked for (0: all cores); CertifyTable checks a memory-L table
  /// on as many.
  unsigned threads = 0;
  /// Memory > 1: the abstraction below is the node graph, and the sets are over nodes.
  WindowAbstraction windows;
  MemorySummary memory_summary;
  runtime::MemoryTable memory_table;  // the emitted controller at memory > 1
  Abstraction abstraction;
  AbstractionSummary abstraction_summary;
  CellSet h;
  FixpointResult fixpoint;
  ControllerChoice choice;
  Theory theory;
  Method method = Method::kMaximal;
  std::optional<FixedFeedback> rounding;  // with Method::kRounding
  runtime::ControllerTable table;         // the emitted controller
  bool table_covers_j = false;
  Certificate certificate;
  bool certificate_checked = false;
  SetCounts sets;
  std::uint64_t invariant_cells = 0;
  BasinSummary maximal_summary;   // of fixpoint.basin under choice
  BasinSummary rounding_summary;  // with Method::kRounding
  bool realizable = false;  // every J cell is in the basin
  double abstraction_seconds = 0, fixpoint_seconds = 0, controller_seconds = 0, certify_seconds = 0;
};

SynthesisResult Synthesize(const Spec& spec, const SynthesisOptions& options = {});

/// Runs the independent certificate on the result's table (what `certify` does in Synthesize);
/// `progress` as for Certify and CertifyMemory. With `ranks`, this is rank 0's part of
/// DistributedCertify (DistributedCertifyMemory at memory L), which every other rank calls at
/// the same time.
void CertifyTable(const Spec& spec, SynthesisResult& result, const StepProgress& progress = {},
                  RankExchange* ranks = nullptr);

/// The spec's system in double precision, as the runtime simulates it.
runtime::LinearSystem ToRuntimeSystem(const Spec& spec);

/// J's counts in `sets`: its outer cells, those outside K, outside the basin and outside the table,
/// the K cells judged by `in_basin` and `in_table`.
void CountJCells(const Spec& spec, const CellRange& k, const std::function<bool(const CellIndex&)>& in_basin,
                 const std::function<bool(const CellIndex&)>& in_table, SetCounts& sets);

/// The H cells of the K grid as a set.
CellSet CellsOf(const Grid& grid, const CellRange& range);

}  // namespace qsc::synth
