// The memory-L certificate (CertifyMemory) on tables built from the independent reference
// (tests/support/memory_reference.hpp): sound tables certify, with the reference's transition counts and
// steps recomputed here; tampered tables are refused naming the node.

#include "qsc/synth/certificate/certify_memory.hpp"
#include "qsc/synth/model/table_header.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <string>

#include "memory_reference.hpp"
#include "qsc/synth/model/spec.hpp"

namespace qsc::synth::testing {
namespace {

Spec MemoryScalar() { return ReadSpec(QSC_SOURCE_DIR "/specs/memory_scalar.json"); }

Spec MemoryScalarNegativeDisturbed() {
  return ParseSpec(R"({"qsc": 1, "name": "memory_scalar_negative", "system": {"A": [[-2]], "B": [[1]],
    "disturbance": {"lower": [0], "upper": [0.25]}},
    "input": {"uniform": {"step": [0.5], "lower": [-3], "upper": [3]}}, "output": {"step": [1]},
    "sets": {"K": {"hypercube": 2.5}, "H": {"hypercube": 1.25}, "J": {"hypercube": 0.5}},
    "synthesis": {"memory": 2}})");
}

Spec MemoryScalarReach() {
  return ParseSpec(R"({"qsc": 1, "name": "memory_scalar_reach", "system": {"A": [[2]], "B": [[1]]},
    "input": {"uniform": {"step": [0.5], "lower": [-3], "upper": [3]}}, "output": {"step": [1]},
    "sets": {"K": {"hypercube": 2.5}, "H": {"hypercube": 1}, "J": {"hypercube": 0.5}},
    "synthesis": {"memory": 2, "objective": "reach"}})");
}

/// The reference test's double integrator (τ = 1/2, 7 × 3 cells): memory 2 covers J.
Spec DoubleIntegrator() { return ReadSpec(QSC_SOURCE_DIR "/specs/memory_coarse_velocity.json"); }

/// specs/sampled/dc_motor.json (full-precision doubles, as scipy samples them) on a coarse grid of
/// 11 × 7 cells with 7 inputs: no two faces of its knowledge and cells meet exactly.
Spec SmallSampledMotor() {
  return ParseSpec(R"({"qsc": 1, "name": "dc_motor_small",
    "system": {"A": [[1.0, 0.04758129098202021], [0.0, 0.9048374180359595]],
               "B": [[0.004837418035959574], [0.19032516392808085]],
               "disturbance": {"lower": [-0.0005, -0.01], "upper": [0.0005, 0.01]}},
    "input": {"uniform": {"step": [4], "lower": [-12], "upper": [12]}}, "output": {"step": [0.04, 0.4]},
    "sets": {"K": {"lower": [-0.22, -1.4], "upper": [0.22, 1.4]}, "H": {"lower": [-0.14, -1.0], "upper": [0.14, 1.0]},
             "J": {"lower": [-0.06, -0.2], "upper": [0.06, 0.2]}}, "synthesis": {"memory": 2}})");
}

// ---------------------------------------------------------------- tables from the reference

std::string CellString(const std::vector<std::int64_t>& c) {
  std::string s = "[";
  for (std::size_t i = 0; i < c.size(); ++i) s += (i ? ", " : "") + std::to_string(c[i]);
  return s + "]";
}

/// "[0], 3, [1]": the window as the certificate names it.
std::string WindowString(const runtime::MemoryNode& node, std::size_t n) {
  std::string s;
  for (std::size_t t = 0; t * n < node.cells.size(); ++t) {
    if (t > 0) s += ", " + std::to_string(node.inputs[t - 1]) + ", ";
    s += CellString({node.cells.begin() + static_cast<std::ptrdiff_t>(t * n),
                     node.cells.begin() + static_cast<std::ptrdiff_t>((t + 1) * n)});
  }
  return s;
}

std::vector<std::int64_t> LastCell(const WindowKey& key, std::size_t n) { return {key.end() - static_cast<std::ptrdiff_t>(n), key.end()}; }

struct Built {
  runtime::MemoryTable table;
  std::vector<WindowKey> keys;              // per node
  std::map<WindowKey, std::uint32_t> index;  // window → node
  std::vector<std::uint8_t> safe;
  std::uint64_t transitions = 0;
  std::optional<std::uint32_t> max_steps;
};

// Fills node v's input and `next` from the reference's successors of (window, u).
void SetInput(Built& b, const MemoryReference& ref, std::uint32_t v, std::int32_t u, std::size_t n) {
  runtime::MemoryNode& node = b.table.nodes[v];
  node.input = u;
  node.next.clear();
  if (u < 0) return;
  for (const WindowKey& t : ref.successors.at({b.keys[v], static_cast<std::uint32_t>(u)}))
    node.next.emplace_back(LastCell(t, n), b.index.at(t));
  std::sort(node.next.begin(), node.next.end());
}

// The worst-case steps of a closed loop, by plain recursion: F is the largest set of Safe nodes
// closed under the loop's successors (for reach: the Safe nodes); nullopt where a cycle outside F
// is reachable.
std::vector<std::optional<std::uint32_t>> PlainSteps(const Built& b, bool reach) {
  const std::size_t count = b.table.nodes.size();
  std::vector<bool> in_f(count);
  for (std::size_t v = 0; v < count; ++v) in_f[v] = b.safe[v];
  for (bool changed = !reach; changed;) {
    changed = false;
    for (std::size_t v = 0; v < count; ++v)
      for (const auto& [cell, t] : b.table.nodes[v].next)
        if (in_f[v] && !in_f[t]) in_f[v] = false, changed = true;
  }
  std::vector<int> state(count, 0);  // 0 new, 1 on the stack, 2 done
  std::vector<std::optional<std::uint32_t>> steps(count);
  std::function<void(std::size_t)> visit = [&](std::size_t v) {
    state[v] = 1;
    if (in_f[v]) {
      steps[v] = 0;
    } else {
      std::optional<std::uint32_t> longest = 0;
      if (b.table.nodes[v].next.empty()) longest.reset();
      for (const auto& [cell, t] : b.table.nodes[v].next) {
        if (state[t] == 0) visit(t);
        if (state[t] == 1 || !steps[t]) longest.reset();
        if (longest) longest = std::max(*longest, *steps[t]);
      }
      if (longest) steps[v] = *longest + 1;
    }
    state[v] = 2;
  };
  for (std::size_t v = 0; v < count; ++v)
    if (state[v] == 0) visit(v);
  return steps;
}

/// A table over the reference's basin nodes: inputs keeping the invariant nodes invariant, then
/// attractor inputs (every successor already ranked, lowest rank first), so that steps are finite.
/// For reach the Safe nodes have no input.
Built TableFromReference(const Spec& spec, const MemoryReference& ref, unsigned memory) {
  const std::size_t n = spec.n();
  const bool reach = spec.objective == Objective::kReach;
  Built b;
  static_cast<runtime::TableHeader&>(b.table) = TableHeaderOf(spec);
  b.table.memory = memory;
  for (const auto& [key, facts] : ref.windows) {
    if (!facts.basin) continue;
    runtime::MemoryNode node;
    const std::size_t l = (key.size() + 1) / (n + 1);
    for (std::size_t t = 0; t < l; ++t) {
      if (t > 0) node.inputs.push_back(static_cast<std::int32_t>(key[t * (n + 1) - 1]));
      for (std::size_t i = 0; i < n; ++i) node.cells.push_back(key[t * (n + 1) + i]);
    }
    b.index[key] = static_cast<std::uint32_t>(b.table.nodes.size());
    b.keys.push_back(key);
    b.safe.push_back(facts.safe);
    b.table.nodes.push_back(std::move(node));
  }
  const std::size_t count = b.table.nodes.size();
  const auto inputs = static_cast<std::uint32_t>(spec.inputs.size());
  std::vector<int> rank(count, -1);
  std::vector<std::int32_t> choice(count, -1);
  auto all_in = [&](std::uint32_t v, std::uint32_t u, const std::function<bool(const WindowKey&)>& in) {
    const auto it = ref.successors.find({b.keys[v], u});
    if (it == ref.successors.end()) return false;  // out
    return std::all_of(it->second.begin(), it->second.end(), in);
  };
  for (std::uint32_t v = 0; v < count; ++v) {
    if (reach ? !b.safe[v] : !ref.windows.at(b.keys[v]).invariant) continue;
    rank[v] = 0;
    if (reach) continue;
    for (std::uint32_t u = 0; u < inputs && choice[v] < 0; ++u)
      if (all_in(v, u, [&](const WindowKey& t) { return ref.windows.at(t).invariant; })) choice[v] = static_cast<std::int32_t>(u);
    EXPECT_GE(choice[v], 0) << "an invariant node without an invariant input";
  }
  for (int r = 1;; ++r) {
    std::vector<std::uint32_t> ranked;
    for (std::uint32_t v = 0; v < count; ++v) {
      if (rank[v] >= 0) continue;
      for (std::uint32_t u = 0; u < inputs && choice[v] < 0; ++u)
        if (all_in(v, u, [&](const WindowKey& t) {
              const auto it = b.index.find(t);
              return it != b.index.end() && rank[it->second] >= 0;
            }))
          choice[v] = static_cast<std::int32_t>(u), ranked.push_back(v);
    }
    if (ranked.empty()) break;
    for (std::uint32_t v : ranked) rank[v] = r;
  }
  for (std::uint32_t v = 0; v < count; ++v) {
    EXPECT_GE(rank[v], 0) << "a basin node the attractor does not reach";
    SetInput(b, ref, v, choice[v], n);
    b.transitions += b.table.nodes[v].next.size();
  }
  const auto steps = PlainSteps(b, reach);
  for (std::uint32_t v = 0; v < count; ++v) {
    EXPECT_TRUE(steps[v].has_value());
    b.table.nodes[v].steps = steps[v];
    if (steps[v]) b.max_steps = std::max(b.max_steps.value_or(0), *steps[v]);
  }
  return b;
}

void ExpectCertified(const Spec& spec, const MemoryReference& ref, const Built& b, unsigned memory) {
  const Certificate c = CertifyMemory(spec, b.table, memory);
  EXPECT_TRUE(c.ok) << c.failure;
  EXPECT_FALSE(c.undecided);
  EXPECT_TRUE(c.j_covered) << c.failure;
  EXPECT_TRUE(c.solves_spec());
  EXPECT_EQ(c.entries, b.table.nodes.size());
  EXPECT_EQ(c.transitions, b.transitions);  // the LPs' met cells are the reference's successors
  EXPECT_EQ(c.j_cells, ref.j_cells);
  EXPECT_EQ(c.j_cells_uncovered, 0u);
  EXPECT_EQ(c.max_steps, b.max_steps);
  EXPECT_EQ(c.unbounded_entries, 0u);
  EXPECT_GT(c.linear_programs, 0u);
}

// The certificate refuses `table`, naming node v of `b` (its window text) and its current cell.
void ExpectRefused(const Spec& spec, const runtime::MemoryTable& table, unsigned memory, const std::string& prefix,
                   const std::string& contains, const std::vector<std::int64_t>& cell) {
  const Certificate c = CertifyMemory(spec, table, memory);
  EXPECT_FALSE(c.ok);
  EXPECT_FALSE(c.undecided) << c.failure;
  EXPECT_EQ(c.failure.rfind(prefix, 0), 0u) << c.failure << "\nexpected to start with: " << prefix;
  EXPECT_NE(c.failure.find(contains), std::string::npos) << c.failure << "\nexpected to contain: " << contains;
  EXPECT_EQ(c.failing_cell, cell) << c.failure;
}

std::vector<std::int64_t> Current(const runtime::MemoryNode& node, std::size_t n) {
  return {node.cells.end() - static_cast<std::ptrdiff_t>(n), node.cells.end()};
}

// Every tampering of the brief, on a certified table.
void ExpectTamperedRefused(const Spec& spec, const MemoryReference& ref, const Built& b, unsigned memory) {
  const std::size_t n = spec.n(), count = b.table.nodes.size();
  const auto inputs = static_cast<std::uint32_t>(spec.inputs.size());
  auto name = [&](const runtime::MemoryNode& node) { return "node " + WindowString(node, n); };

  {  // an input under which the pair can leave K
    SCOPED_TRACE("input leaving K");
    bool found = false;
    for (std::uint32_t v = 0; v < count && !found; ++v)
      for (std::uint32_t u = 0; u < inputs && !found; ++u) {
        if (!ref.out.contains({b.keys[v], u})) continue;
        found = true;
        Built t = b;
        t.table.nodes[v].input = static_cast<std::int32_t>(u);
        ExpectRefused(spec, t.table, memory, name(b.table.nodes[v]) + " with input " + std::to_string(u) + " can leave K (reaches cell ",
                      "", Current(b.table.nodes[v], n));
      }
    EXPECT_TRUE(found);
  }
  const std::uint32_t v = static_cast<std::uint32_t>(count / 2);  // a node in the middle
  const runtime::MemoryNode& node = b.table.nodes[v];
  const std::string with = name(node) + " with input " + std::to_string(node.input);
  ASSERT_GE(node.input, 0);
  ASSERT_FALSE(node.next.empty());
  {
    SCOPED_TRACE("next entry removed");
    Built t = b;
    auto& next = t.table.nodes[v].next;
    const auto removed = next.back().first;
    next.pop_back();
    ExpectRefused(spec, t.table, memory, with + " reaches cell " + CellString(removed) + ", which has no next entry", "",
                  Current(node, n));
  }
  {
    SCOPED_TRACE("next entry at a wrong node");
    Built t = b;
    auto& entry = t.table.nodes[v].next.front();
    entry.second = (entry.second + 1) % static_cast<std::uint32_t>(count);
    ExpectRefused(spec, t.table, memory,
                  with + ": the next entry for cell " + CellString(entry.first) + " points at node " +
                      WindowString(b.table.nodes[entry.second], n) + ", which is neither node " +
                      WindowString(b.table.nodes[b.table.nodes[v].next.front().second], n) + " nor a translate of it",
                  "", Current(node, n));
  }
  {
    SCOPED_TRACE("next entry for a cell not met");
    Built t = b;
    auto& next = t.table.nodes[v].next;
    std::vector<std::int64_t> extra = next.back().first;
    extra[0] += 100;  // far beyond the image (and K)
    next.emplace_back(extra, 0);
    ExpectRefused(spec, t.table, memory, with + " has a next entry for cell " + CellString(extra) + ", which it cannot reach",
                  "", Current(node, n));
  }
  {
    SCOPED_TRACE("wrong steps");
    // The node with the most steps (outside F), claiming one fewer, then none.
    std::uint32_t far = 0;
    for (std::uint32_t x = 0; x < count; ++x)
      if (b.table.nodes[x].steps.value_or(0) > b.table.nodes[far].steps.value_or(0)) far = x;
    const runtime::MemoryNode& slow = b.table.nodes[far];
    ASSERT_GT(slow.steps.value_or(0), 0u);
    Built t = b;
    t.table.nodes[far].steps = *slow.steps - 1;
    ExpectRefused(spec, t.table, memory,
                  name(slow) + " claims steps " + std::to_string(*slow.steps - 1) + ", the closed loop needs " +
                      std::to_string(*slow.steps),
                  "", Current(slow, n));
    t.table.nodes[far].steps.reset();
    ExpectRefused(spec, t.table, memory, name(slow) + " claims steps null", "", Current(slow, n));
  }
  {
    SCOPED_TRACE("window with a cell outside K");
    const auto k = memory_reference_detail::InnerRange(spec, spec.K);
    std::uint32_t w = 0;
    while (w < count && b.table.nodes[w].inputs.empty()) ++w;
    ASSERT_LT(w, count);
    Built t = b;
    t.table.nodes[w].cells[0] = k.hi[0] + 1;
    std::vector<std::int64_t> outside(t.table.nodes[w].cells.begin(), t.table.nodes[w].cells.begin() + static_cast<std::ptrdiff_t>(n));
    ExpectRefused(spec, t.table, memory,
                  name(t.table.nodes[w]) + " has cell " + CellString(outside) + ", which is not a cell of K", "",
                  Current(t.table.nodes[w], n));
  }
  {
    SCOPED_TRACE("a cycle outside Safe");
    bool found = false;
    for (std::uint32_t c = 0; c < count && !found; ++c) {
      if (b.safe[c]) continue;
      for (std::uint32_t u = 0; u < inputs && !found; ++u) {
        const auto it = ref.successors.find({b.keys[c], u});
        if (it == ref.successors.end()) continue;
        if (!std::all_of(it->second.begin(), it->second.end(), [&](const WindowKey& k) { return b.index.contains(k); }))
          continue;
        Built t = b;
        SetInput(t, ref, c, static_cast<std::int32_t>(u), n);
        // The nodes on a cycle through c: reachable from c and reaching c.
        std::vector<std::uint8_t> from(count, 0), to(count, 0);
        std::function<void(std::uint32_t)> forward = [&](std::uint32_t x) {
          for (const auto& [cell, y] : t.table.nodes[x].next)
            if (!from[y]) from[y] = 1, forward(y);
        };
        forward(c);
        if (!from[c]) continue;
        for (bool changed = true; changed;) {  // to: nodes reaching c
          changed = false;
          for (std::uint32_t x = 0; x < count; ++x)
            for (const auto& [cell, y] : t.table.nodes[x].next)
              if (!to[x] && (y == c || to[y])) to[x] = 1, changed = true;
        }
        found = true;
        const Certificate cert = CertifyMemory(spec, t.table, memory);
        EXPECT_FALSE(cert.ok);
        EXPECT_NE(cert.failure.find(" lies on a closed-loop cycle that leaves the Safe nodes"), std::string::npos)
            << cert.failure;
        bool named = false;
        for (std::uint32_t x = 0; x < count; ++x)
          if (from[x] && to[x] && !b.safe[x] && cert.failure.rfind(name(t.table.nodes[x]) + " lies", 0) == 0)
            named = cert.failing_cell == Current(t.table.nodes[x], n);
        EXPECT_TRUE(named) << cert.failure;
      }
    }
    EXPECT_TRUE(found);
  }
}

// Every next entry redirected to another node with the same translation key (the engine's
// merged tables point at such translates) keeps the table certified; redirected to a node of the
// same current cell but another key, it is refused. Returns how many entries were redirected.
std::size_t ExpectTranslatesAccepted(const Spec& spec, const MemoryReference& ref, const Built& b, unsigned memory) {
  const std::size_t n = spec.n();
  std::map<std::vector<Rational>, std::vector<std::uint32_t>> by_key;
  for (std::uint32_t v = 0; v < b.table.nodes.size(); ++v) by_key[TranslationKey(spec, b.keys[v])].push_back(v);
  Built t = b;
  std::size_t redirected = 0;
  for (auto& node : t.table.nodes)
    for (auto& [cell, target] : node.next) {
      const auto& same = by_key.at(TranslationKey(spec, b.keys[target]));
      if (same.size() > 1) target = same[same[0] == target ? 1 : 0], ++redirected;
    }
  const Certificate c = CertifyMemory(spec, t.table, memory);
  EXPECT_TRUE(c.ok) << c.failure;
  EXPECT_EQ(c.transitions, b.transitions);
  for (std::uint32_t v = 0; v < b.table.nodes.size(); ++v)
    for (const auto& [cell, target] : b.table.nodes[v].next)
      for (std::uint32_t other = 0; other < b.table.nodes.size(); ++other) {
        if (Current(b.table.nodes[other], n) != cell ||
            TranslationKey(spec, b.keys[other]) == TranslationKey(spec, b.keys[target]))
          continue;
        Built wrong = b;
        for (auto& entry : wrong.table.nodes[v].next)
          if (entry.first == cell) entry.second = other;
        EXPECT_FALSE(CertifyMemory(spec, wrong.table, memory).ok);
        return redirected;
      }
  ADD_FAILURE() << "no node of another key with the same current cell";
  return redirected;
}

// ---------------------------------------------------------------- tests

TEST(CertifyMemory, MemoryScalarAtMemoryTwoAndThree) {
  const Spec spec = MemoryScalar();
  for (const auto& [memory, basin] : {std::pair{2u, 80u}, std::pair{3u, 943u}}) {
    SCOPED_TRACE(memory);
    const MemoryReference ref = ReferenceMemory(spec, memory);
    ASSERT_EQ(ref.basin_nodes, basin);
    ASSERT_TRUE(ref.j_covered);
    const Built b = TableFromReference(spec, ref, memory);
    EXPECT_EQ(b.table.nodes.size(), basin);
    ExpectCertified(spec, ref, b, memory);
    if (memory == 2) ExpectTamperedRefused(spec, ref, b, memory);
    EXPECT_GT(ExpectTranslatesAccepted(spec, ref, b, memory), 0u);
  }
}

// The nodes are checked on several threads, each over a range of its own: the verdict, the
// counts that do not depend on what a thread has cached, and the failure named are one thread's,
// the first failing node's wherever the failures lie.
TEST(CertifyMemory, ThreadsChangeNeitherTheVerdictNorTheFailureNamed) {
  const Spec spec = MemoryScalar();
  const std::size_t n = spec.n();
  const MemoryReference ref = ReferenceMemory(spec, 3);
  const Built b = TableFromReference(spec, ref, 3);
  const auto count = static_cast<std::uint32_t>(b.table.nodes.size());
  ASSERT_GE(count, 3 * 256u);  // enough nodes for three threads
  const Certificate one = CertifyMemory(spec, b.table, 3, {}, 1);
  ASSERT_TRUE(one.ok) << one.failure;
  for (const unsigned threads : {2u, 3u}) {
    const Certificate c = CertifyMemory(spec, b.table, 3, {}, threads);
    EXPECT_TRUE(c.ok) << c.failure;
    EXPECT_EQ(c.transitions, one.transitions);
    EXPECT_EQ(c.candidates, one.candidates);
    EXPECT_EQ(c.max_steps, one.max_steps);
  }
  std::vector<std::uint32_t> with_next;
  for (std::uint32_t v = 0; v < count; ++v)
    if (b.table.nodes[v].input >= 0 && !b.table.nodes[v].next.empty()) with_next.push_back(v);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 12; ++trial) {
    Built t = b;
    std::uint32_t first = count;
    for (int broken = 0; broken < 2; ++broken) {  // each loses a next entry
      const std::uint32_t v = with_next[std::uniform_int_distribution<std::size_t>(0, with_next.size() - 1)(rng)];
      t.table.nodes[v].next.pop_back();
      first = std::min(first, v);
    }
    SCOPED_TRACE("first broken node #" + std::to_string(first));
    const std::string expected = "node " + WindowString(b.table.nodes[first], n) + " with input " +
                                 std::to_string(b.table.nodes[first].input) + " reaches cell ";
    for (const unsigned threads : {1u, 2u, 3u}) {
      const Certificate c = CertifyMemory(spec, t.table, 3, {}, threads);
      EXPECT_FALSE(c.ok);
      EXPECT_EQ(c.failure.rfind(expected, 0), 0u) << threads << " threads: " << c.failure;
      EXPECT_EQ(c.failing_cell, Current(b.table.nodes[first], n)) << threads << " threads";
    }
  }
}

// A = 2 − 10^-19: the offsets need a denominator beyond 64 bits in cell units, so the
// certificate keeps them as rationals; it decides the same way.
TEST(CertifyMemory, OffsetsBeyondSixtyFourBitsStayExact) {
  const Spec spec = ParseSpec(R"({"qsc": 1, "name": "memory_scalar_fine", "system": {"A": [[1.9999999999999999999]], "B": [[1]]},
    "input": {"uniform": {"step": [0.5], "lower": [-3], "upper": [3]}}, "output": {"step": [1]},
    "sets": {"K": {"hypercube": 2.5}, "H": {"hypercube": 1}, "J": {"hypercube": 0.5}}, "synthesis": {"memory": 2}})");
  const MemoryReference ref = ReferenceMemory(spec, 2);
  ASSERT_TRUE(ref.j_covered);
  const Built b = TableFromReference(spec, ref, 2);
  ExpectCertified(spec, ref, b, 2);
  ExpectTamperedRefused(spec, ref, b, 2);
  ExpectTranslatesAccepted(spec, ref, b, 2);
}

// A sampled plant (every window nearly a class of its own, no exact contact of faces): its LPs are
// decided from floating-point answers checked exactly, and the certificate still accepts exactly
// the reference's table and refuses every tampering of it.
TEST(CertifyMemory, SampledPlantIsDecidedFromCheckedFloatingPointAnswers) {
  {
    const Spec spec = SmallSampledMotor();
    const MemoryReference ref = ReferenceMemory(spec, 2);
    ASSERT_TRUE(ref.j_covered);
    const Built b = TableFromReference(spec, ref, 2);
    ExpectCertified(spec, ref, b, 2);
    const Certificate c = CertifyMemory(spec, b.table, 2);
    EXPECT_GT(c.guided_programs, c.linear_programs * 9 / 10);
    ExpectTamperedRefused(spec, ref, b, 2);
  }
}

TEST(CertifyMemory, NegativeADisturbed) {
  const Spec spec = MemoryScalarNegativeDisturbed();
  const MemoryReference ref = ReferenceMemory(spec, 2);
  ASSERT_EQ(ref.basin_nodes, 92u);
  const Built b = TableFromReference(spec, ref, 2);
  ExpectCertified(spec, ref, b, 2);
  ExpectTamperedRefused(spec, ref, b, 2);
}

TEST(CertifyMemory, DoubleIntegratorAtMemoryTwo) {
  const Spec spec = DoubleIntegrator();
  const MemoryReference ref = ReferenceMemory(spec, 2);
  ASSERT_EQ(ref.basin_nodes, 186u);
  ASSERT_TRUE(ref.j_covered);
  const Built b = TableFromReference(spec, ref, 2);
  ExpectCertified(spec, ref, b, 2);
  ExpectTamperedRefused(spec, ref, b, 2);
}

// A memory-1 machine table (one-cell windows, every next entry at a start node) is certified
// like any other, and its tamperings refused.
TEST(CertifyMemory, SampledMotorAtMemoryOne) {
  const Spec spec = SmallSampledMotor();
  const MemoryReference ref = ReferenceMemory(spec, 1);
  const Built b = TableFromReference(spec, ref, 1);
  ASSERT_FALSE(b.table.nodes.empty());
  ExpectCertified(spec, ref, b, 1);
}

TEST(CertifyMemory, ReachWithoutInputAtSafeNodes) {
  const Spec spec = MemoryScalarReach();
  const MemoryReference ref = ReferenceMemory(spec, 2);
  const Built b = TableFromReference(spec, ref, 2);
  const Certificate c = CertifyMemory(spec, b.table, 2);
  EXPECT_TRUE(c.ok) << c.failure;
  EXPECT_EQ(c.transitions, b.transitions);
  EXPECT_EQ(c.max_steps, b.max_steps);
  // Input −1 away from the Safe nodes is refused, naming the node.
  std::uint32_t v = 0;
  while (v < b.table.nodes.size() && b.safe[v]) ++v;
  ASSERT_LT(v, b.table.nodes.size());
  Built t = b;
  t.table.nodes[v].input = -1;
  t.table.nodes[v].next.clear();
  ExpectRefused(spec, t.table, 2, "node " + WindowString(b.table.nodes[v], 1) + " has no input", "",
                Current(b.table.nodes[v], 1));
  // The same table for practical stability: input −1 is refused even at a Safe node.
  Spec stability = spec;
  stability.objective = Objective::kPracticalStability;
  Built s = b;
  s.table.objective = "practical_stability";
  const Certificate cs = CertifyMemory(stability, s.table, 2);
  EXPECT_FALSE(cs.ok);
  EXPECT_NE(cs.failure.find(" has no input"), std::string::npos) << cs.failure;
}

TEST(CertifyMemory, HeaderMemoryAndCoverage) {
  const Spec spec = MemoryScalar();
  const MemoryReference ref = ReferenceMemory(spec, 2);
  const Built b = TableFromReference(spec, ref, 2);
  {  // the grid must be the spec's output quantizer
    Built t = b;
    t.table.step_exact[0] = "1/2";
    t.table.step[0] = 0.5;
    const Certificate c = CertifyMemory(spec, t.table, 2);
    EXPECT_FALSE(c.ok);
    EXPECT_NE(c.failure.find("grid"), std::string::npos) << c.failure;
  }
  {  // the exact texts and the doubles must agree
    Built t = b;
    t.table.inputs[0][0] += 1e-9;
    EXPECT_FALSE(CertifyMemory(spec, t.table, 2).ok);
  }
  {  // a table of memory 2 is not certified as one of memory 3
    const Certificate c = CertifyMemory(spec, b.table, 3);
    EXPECT_FALSE(c.ok);
    EXPECT_NE(c.failure.find("memory"), std::string::npos) << c.failure;
  }
  {  // beyond the memory the checker handles: not decided, never refuted
    Built t = b;
    t.table.memory = kMaxMemory + 1;
    const Certificate c = CertifyMemory(spec, t.table, kMaxMemory + 1);
    EXPECT_FALSE(c.ok);
    EXPECT_TRUE(c.undecided) << c.failure;
  }
  {  // a window longer than the memory
    Built t = b;
    t.table.memory = 1;
    const Certificate c = CertifyMemory(spec, t.table, 1);
    EXPECT_FALSE(c.ok);
    EXPECT_NE(c.failure.find("more than the memory 1"), std::string::npos) << c.failure;
  }
  {  // a window twice
    Built t = b;
    t.table.nodes.push_back(t.table.nodes.front());
    const Certificate c = CertifyMemory(spec, t.table, 2);
    EXPECT_FALSE(c.ok);
    EXPECT_NE(c.failure.find("appears twice"), std::string::npos) << c.failure;
  }
  {  // a J cell's start node removed: still sound (no node leads to a one-cell window), J not covered
    const auto j = memory_reference_detail::OuterRange(spec, spec.J).Cells().front();
    const std::uint32_t start = b.index.at(j);
    Built t = b;
    t.table.nodes.erase(t.table.nodes.begin() + start);
    for (auto& node : t.table.nodes)
      for (auto& [cell, target] : node.next) {
        ASSERT_NE(target, start);
        if (target > start) --target;
      }
    const Certificate c = CertifyMemory(spec, t.table, 2);
    EXPECT_TRUE(c.ok) << c.failure;
    EXPECT_FALSE(c.j_covered);
    EXPECT_EQ(c.j_cells_uncovered, 1u);
    EXPECT_EQ(c.failing_cell, j);
    EXPECT_EQ(c.failure, "J cell " + CellString(j) + " has no start node");
  }
}

}  // namespace
}  // namespace qsc::synth::testing
