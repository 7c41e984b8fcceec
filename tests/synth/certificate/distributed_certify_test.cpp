#include "qsc/synth/certificate/distributed_certify.hpp"

#include <gtest/gtest.h>

#include <random>
#include <tuple>
#include <string>
#include <thread>

#include "qsc/synth/certificate/certify_memory.hpp"
#include "qsc/synth/model/table_header.hpp"
#include "qsc/synth/pipeline/synthesis.hpp"

namespace qsc::synth {
namespace {

Spec Load(const std::string& path) { return ReadSpec(std::string(QSC_SOURCE_DIR) + "/" + path); }

// Every rank on its own thread, `certify(root, exchange)` on each; rank 0's certificate.
template <class F>
Certificate RunOnRanks(unsigned ranks, F&& certify) {
  auto exchanges = InProcessExchanges(ranks);
  std::vector<Certificate> results(ranks);
  std::vector<std::thread> threads;
  for (unsigned r = 0; r < ranks; ++r) threads.emplace_back([&, r] { results[r] = certify(r == 0, *exchanges[r]); });
  for (std::thread& t : threads) t.join();
  for (unsigned r = 1; r < ranks; ++r) EXPECT_EQ(results[r].entries, 0u) << "rank " << r;
  return results[0];
}

Certificate OnRanks(const Spec& spec, const runtime::ControllerTable& table, unsigned ranks) {
  return RunOnRanks(ranks, [&](bool root, RankExchange& exchange) {
    return DistributedCertify(spec, root ? &table : nullptr, exchange);
  });
}

// The verdict, and (`counts`, when the reference passed) the counts both certificates count alike.
void ExpectSameVerdictAndCounts(const Certificate& single, const Certificate& ranked, bool counts) {
  SCOPED_TRACE(std::string("in one process: ") + (single.ok ? "ok" : single.failure) +
               "; on ranks: " + (ranked.ok ? "ok" : ranked.failure));
  EXPECT_EQ(ranked.ok, single.ok);
  EXPECT_EQ(ranked.undecided, single.undecided);
  EXPECT_EQ(ranked.j_covered, single.j_covered);
  EXPECT_EQ(ranked.entries, single.entries);
  if (!counts || !single.ok) return;
  EXPECT_EQ(ranked.transitions, single.transitions);
  EXPECT_EQ(ranked.j_cells, single.j_cells);
  EXPECT_EQ(ranked.j_cells_uncovered, single.j_cells_uncovered);
  EXPECT_EQ(ranked.max_steps, single.max_steps);
  EXPECT_EQ(ranked.unbounded_entries, single.unbounded_entries);
  EXPECT_EQ(ranked.arithmetic, single.arithmetic);
  EXPECT_EQ(ranked.failure, single.failure);  // the first J cell without entry, if any
  EXPECT_EQ(ranked.failing_cell, single.failing_cell);
  EXPECT_GE(ranked.linear_programs + ranked.projected_decisions, single.linear_programs + single.projected_decisions);
}

// The single-process certificate (strong components of the whole closed loop) is the reference.
void ExpectSameVerdict(const Spec& spec, const runtime::ControllerTable& table, unsigned ranks, bool counts) {
  SCOPED_TRACE(spec.name + " on " + std::to_string(ranks) + " ranks");
  const Certificate single = Certify(spec, table);
  const Certificate ranked = OnRanks(spec, table, ranks);
  ExpectSameVerdictAndCounts(single, ranked, counts);
  if (!counts || !single.ok) return;
  EXPECT_EQ(ranked.candidates, single.candidates);
  EXPECT_EQ(ranked.projection_rows, single.projection_rows);
}

runtime::ControllerTable TableOf(const Spec& spec) { return Synthesize(spec, {.certify = false}).table; }

const char* const kSpecs[] = {"specs/canon_unstable.json", "specs/double_integrator.json", "specs/two_input.json",
                              "specs/scalar_unstable.json", "specs/canon3.json",         "tests/data/mpi_reach.json",
                              "tests/data/mpi_invariance.json"};

TEST(DistributedCertify, GivesCertifysVerdictAndCountsOnSynthesizedTables) {
  for (const char* path : kSpecs) {
    const Spec spec = Load(path);
    const runtime::ControllerTable table = TableOf(spec);
    for (unsigned ranks = 1; ranks <= 4; ++ranks) ExpectSameVerdict(spec, table, ranks, true);
  }
}

// Cell k is [k - 1/2, k + 1/2); under input u and w in [0, 1/2] it meets cells k + u and k + u + 1.
// F = {2, 3} (H is 2..5); cell 4 may stay on itself in H for any number of steps before 5, 6 or 7
// and then F: it claims null; Certify, written without claims checked one by one, agrees.
TEST(DistributedCertify, CertifiesAnEntryWithoutBound) {
  const Spec spec = Load("tests/data/unbounded_steps.json");
  runtime::ControllerTable table;
  static_cast<runtime::TableHeader&>(table) = TableHeaderOf(spec);
  // cell: input index (into -5, -4, -1, 0, 1), steps
  const std::vector<std::tuple<std::int64_t, std::int32_t, std::optional<std::uint32_t>>> entries{
      {2, 3, 0}, {3, 2, 0}, {4, 3, std::nullopt}, {5, 4, 2}, {6, 1, 1}, {7, 0, 1}};
  for (const auto& [cell, input, steps] : entries) table.Add(std::vector<std::int64_t>{cell}, input, steps);
  const Certificate single = Certify(spec, table);
  ASSERT_TRUE(single.ok) << single.failure;
  ASSERT_EQ(single.unbounded_entries, 1u);
  for (unsigned ranks = 1; ranks <= 4; ++ranks) ExpectSameVerdict(spec, table, ranks, true);
  // Cell 5's claim of 2 changed to null: then 4 and 5 claim null, and Certify finds 5 bounded.
  runtime::ControllerTable changed = table;
  changed.set_steps(3, std::nullopt);
  for (unsigned ranks = 1; ranks <= 4; ++ranks) ExpectSameVerdict(spec, changed, ranks, false);
  // Cell 4 sent to F at once (input 0: cells 3 and 4 again): it is in F and needs 0, not null.
  runtime::ControllerTable into_f;
  static_cast<runtime::TableHeader&>(into_f) = table;
  for (std::size_t i = 0; i < table.size(); ++i) into_f.Add(table.cell(i), i == 2 ? 2 : table.input(i), table.steps(i));
  ASSERT_FALSE(Certify(spec, into_f).ok);
  for (unsigned ranks = 1; ranks <= 4; ++ranks) ExpectSameVerdict(spec, into_f, ranks, false);
}

TEST(DistributedCertify, ALargerTableThanTheSpecsOn5Ranks) {
  const Spec spec = Load("tests/data/mpi_long_first_axis.json");
  ExpectSameVerdict(spec, TableOf(spec), 5, true);
}

// Faults of every kind, in entries drawn with a fixed seed: the same verdict as Certify's.
TEST(DistributedCertify, RefutesWhatCertifyRefutes) {
  std::mt19937 random(20261217);
  int refuted = 0, trials = 0;
  for (const char* path : kSpecs) {
    const Spec spec = Load(path);
    const runtime::ControllerTable table = TableOf(spec);
    if (table.empty()) continue;
    for (int fault = 0; fault < 7; ++fault) {
      for (int draw = 0; draw < 4; ++draw) {
        const std::size_t e = std::uniform_int_distribution<std::size_t>(0, table.size() - 1)(random);
        runtime::ControllerTable changed = table;
        const std::optional<std::uint32_t> steps = table.steps(e);
        switch (fault) {
          case 0: changed.set_steps(e, steps.value_or(0) + 1); break;
          case 1: changed.set_steps(e, steps && *steps > 0 ? *steps - 1 : 2); break;
          case 2: changed.set_steps(e, steps ? std::nullopt : std::optional<std::uint32_t>(1)); break;
          case 3: changed.set_steps(e, 0); break;
          case 4:
            changed.KeepIf([&](std::size_t i) { return i != e; });
            break;
          case 5: {
            // Another input, with the steps the single-process certificate then recomputes.
            runtime::ControllerTable other;
            static_cast<runtime::TableHeader&>(other) = table;
            for (std::size_t i = 0; i < table.size(); ++i)
              other.Add(table.cell(i), i == e ? static_cast<std::int32_t>((table.input(i) + 1) % spec.inputs.size()) : table.input(i),
                        table.steps(i));
            changed = other;
            break;
          }
          default:
            changed.set_steps(e, std::nullopt);
            break;
        }
        const unsigned ranks = 1 + static_cast<unsigned>(trials % 4);
        ++trials;
        refuted += !Certify(spec, changed).ok;
        ExpectSameVerdict(spec, changed, ranks, false);
      }
    }
  }
  EXPECT_GT(refuted, trials / 2) << "the faults should mostly be refuted";
}

TEST(DistributedCertify, RefusesATableOfAnotherSpecOnEveryRank) {
  const Spec spec = Load("specs/canon_unstable.json");
  const runtime::ControllerTable other = TableOf(Load("specs/double_integrator.json"));
  const Certificate ranked = OnRanks(spec, other, 3);
  EXPECT_FALSE(ranked.ok);
  EXPECT_EQ(ranked.failure, Certify(spec, other).failure);
}

// CertifyMemory (the strong components of the whole closed loop over the nodes) is the reference,
// on one thread, so that every node shares its answers (the LP count is a lower bound).
void ExpectSameMemoryVerdict(const Spec& spec, const runtime::MemoryTable& table, unsigned memory, unsigned ranks,
                             bool counts) {
  SCOPED_TRACE(spec.name + " at memory " + std::to_string(memory) + " on " + std::to_string(ranks) + " ranks");
  const Certificate ranked = RunOnRanks(ranks, [&](bool root, RankExchange& exchange) {
    return DistributedCertifyMemory(spec, root ? &table : nullptr, memory, exchange);
  });
  ExpectSameVerdictAndCounts(CertifyMemory(spec, table, memory, {}, 1), ranked, counts);
}

struct MemoryCase {
  const char* path;
  unsigned memory;
};
const MemoryCase kMemorySpecs[] = {{"specs/memory_scalar.json", 2},      {"specs/memory_coarse_velocity.json", 2},
                                   {"specs/memory_position_only.json", 2}, {"specs/memory_coarse_velocity.json", 3},
                                   {"tests/data/mpi_reach.json", 2}};

runtime::MemoryTable MemoryTableOf(const Spec& spec, unsigned memory) {
  return Synthesize(spec, {.memory = memory, .certify = false}).memory_table;
}

TEST(DistributedCertifyMemory, GivesCertifyMemorysVerdictAndCountsOnSynthesizedTables) {
  for (const MemoryCase& c : kMemorySpecs) {
    const Spec spec = Load(c.path);
    const runtime::MemoryTable table = MemoryTableOf(spec, c.memory);
    for (unsigned ranks = 1; ranks <= 4; ++ranks) ExpectSameMemoryVerdict(spec, table, c.memory, ranks, true);
  }
}

// Faults of every kind, in nodes drawn with a fixed seed: the same verdict as CertifyMemory's.
TEST(DistributedCertifyMemory, RefutesWhatCertifyMemoryRefutes) {
  std::mt19937 random(20261221);
  int refuted = 0, trials = 0;
  for (const MemoryCase& c : kMemorySpecs) {
    const Spec spec = Load(c.path);
    const runtime::MemoryTable table = MemoryTableOf(spec, c.memory);
    if (table.nodes.empty()) continue;
    for (int fault = 0; fault < 8; ++fault) {
      for (int draw = 0; draw < 2; ++draw) {
        const auto v = std::uniform_int_distribution<std::uint32_t>(0, static_cast<std::uint32_t>(table.nodes.size() - 1))(random);
        runtime::MemoryTable changed = table;
        runtime::MemoryNode& node = changed.nodes[v];
        const std::optional<std::uint32_t> steps = node.steps;
        switch (fault) {
          case 0: node.steps = steps.value_or(0) + 1; break;
          case 1: node.steps = steps && *steps > 0 ? *steps - 1 : 2; break;
          case 2: node.steps = steps ? std::nullopt : std::optional<std::uint32_t>(1); break;
          case 3: node.steps = 0; break;
          case 4: node.input = static_cast<std::int32_t>((node.input + 1) % static_cast<std::int32_t>(spec.inputs.size())); break;
          case 5:  // a next entry at another node
            if (!node.next.empty()) node.next.back().second = (node.next.back().second + 1) % changed.nodes.size();
            break;
          case 6:  // a next entry dropped
            if (!node.next.empty()) node.next.pop_back();
            break;
          default: {  // the node dropped, the others renumbered (those pointing at it now at node 0)
            changed.nodes.erase(changed.nodes.begin() + v);
            for (runtime::MemoryNode& other : changed.nodes)
              for (auto& [cell, target] : other.next) target = target == v ? 0 : target > v ? target - 1 : target;
            changed.Index();
            break;
          }
        }
        const unsigned ranks = 1 + static_cast<unsigned>(trials % 4);
        ++trials;
        refuted += !CertifyMemory(spec, changed, c.memory).ok;
        ExpectSameMemoryVerdict(spec, changed, c.memory, ranks, false);
      }
    }
  }
  EXPECT_GT(refuted, trials / 2) << "the faults should mostly be refuted";
}

}  // namespace
}  // namespace qsc::synth
