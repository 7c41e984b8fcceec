#include "targets.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <optional>

#include "qsc/runtime/friction/testbed.hpp"
#include "qsc/runtime/tables/memory_table.hpp"
#include "qsc/runtime/tables/memory_table_binary.hpp"
#include "qsc/runtime/tables/table_binary.hpp"
#include "qsc/synth/abstraction/abstraction.hpp"
#include "qsc/synth/certificate/certify.hpp"
#include "qsc/synth/model/spec.hpp"
#include "qsc/synth/pipeline/synthesis.hpp"
#include "qsct_format.hpp"

namespace qsc::fuzz {
namespace {

[[noreturn]] void Broken(const std::string& what) {
  std::fprintf(stderr, "fuzz property broken: %s\n", what.c_str());
  std::abort();
}

// A memoryless and a memory table are equal when they write the same text.
template <class Table, class Write, class Parse>
void ExpectRoundTrip(const Table& table, Write write, Parse parse, const char* format) {
  const std::string text = write(table);
  if (write(parse(text)) != text) Broken(std::string(format) + ": a table read back differs from the one written");
}

// The small 2-D fixture of the certificate target: canon_unstable's spec (an unstable
// controllable canonical form, 289 K cells x 25 inputs), the engine's certified table, and the
// explicit abstraction (the exact test, not the certificate's geometry) as the oracle.
struct CertifyFixture {
  synth::Spec spec;
  runtime::ControllerTable table;
  synth::Abstraction abstraction;
  synth::CellRange h_cells;
};

const CertifyFixture& Fixture() {
  static const CertifyFixture fixture = [] {
    CertifyFixture f;
    f.spec = synth::ParseSpec(R"({"qsc": 1, "name": "canon_unstable",
      "system": {"A": [[0, 1], [-2, 3]], "B": [[0], [1]]},
      "input": {"uniform": {"step": [0.5], "lower": [-6], "upper": [6]}},
      "output": {"step": [0.25, 0.25]},
      "sets": {"K": {"hypercube": 2.125}, "H": {"hypercube": 0.625}, "J": {"hypercube": 1.5}}})");
    synth::SynthesisOptions options;
    options.certify = false;
    f.table = synth::Synthesize(f.spec, options).table;
    synth::AbstractionOptions explicit_lists;
    explicit_lists.storage = synth::Storage::kExplicit;
    f.abstraction = synth::BuildAbstraction(f.spec, explicit_lists);
    f.h_cells = synth::InnerCells(f.spec.H, f.spec.step, f.spec.offset);
    return f;
  }();
  return fixture;
}

// Sound by the exact abstraction: every entry a K cell with a valid input whose pair stays in K
// and whose successors all have entries, and no closed-loop cycle through a cell outside H.
bool SoundByAbstraction(const CertifyFixture& f, const runtime::ControllerTable& table) {
  const synth::Grid& grid = f.abstraction.grid();
  const std::size_t count = table.size();
  std::vector<std::vector<std::uint32_t>> next(count);  // entry -> entries
  for (std::size_t e = 0; e < count; ++e) {
    const synth::CellIndex cell(table.cell(e).begin(), table.cell(e).end());
    if (!grid.Contains(cell)) return false;
    const std::int32_t u = table.input(e);
    if (u < 0 || static_cast<std::size_t>(u) >= f.spec.inputs.size()) return false;
    const auto view = f.abstraction.cell(grid.Id(cell));
    if (view.out(static_cast<std::uint32_t>(u))) return false;
    bool closed = true;
    view.ForEachSuccessor(static_cast<std::uint32_t>(u), [&](std::uint32_t t) {
      const synth::CellIndex target = grid.Index(t);
      const std::size_t at = table.Find(std::vector<std::int64_t>(target.begin(), target.end()));
      if (at == runtime::ControllerTable::kNotFound) closed = false;
      else next[e].push_back(static_cast<std::uint32_t>(at));
    });
    if (!closed) return false;
  }
  // Tarjan's strongly connected components, iteratively: a component with a cycle (two or more
  // entries, or a self-loop) must lie in H.
  constexpr std::uint32_t kUnseen = ~0u;
  std::vector<std::uint32_t> index(count, kUnseen), low(count), stack;
  std::vector<bool> on_stack(count);
  std::uint32_t counter = 0;
  for (std::uint32_t root = 0; root < count; ++root) {
    if (index[root] != kUnseen) continue;
    std::vector<std::pair<std::uint32_t, std::size_t>> frames{{root, 0}};
    index[root] = low[root] = counter++;
    stack.push_back(root);
    on_stack[root] = true;
    while (!frames.empty()) {
      auto& [v, k] = frames.back();
      if (k < next[v].size()) {
        const std::uint32_t w = next[v][k++];
        if (index[w] == kUnseen) {
          index[w] = low[w] = counter++;
          stack.push_back(w);
          on_stack[w] = true;
          frames.emplace_back(w, 0);
        } else if (on_stack[w]) {
          low[v] = std::min(low[v], index[w]);
        }
        continue;
      }
      const std::uint32_t done = v;
      frames.pop_back();
      if (!frames.empty()) low[frames.back().first] = std::min(low[frames.back().first], low[done]);
      if (low[done] != index[done]) continue;
      std::vector<std::uint32_t> component;
      for (std::uint32_t w = kUnseen; w != done;) {
        w = stack.back();
        stack.pop_back();
        on_stack[w] = false;
        component.push_back(w);
      }
      const bool cycle = component.size() > 1 || std::count(next[done].begin(), next[done].end(), done) > 0;
      if (!cycle) continue;
      for (std::uint32_t w : component) {
        const synth::CellIndex cell(table.cell(w).begin(), table.cell(w).end());
        if (!f.h_cells.Contains(cell)) return false;
      }
    }
  }
  return true;
}

}  // namespace

void Spec(std::string_view data) {
  try {
    const synth::Spec spec = synth::ParseSpec(data);
    if (spec.step.empty() || spec.inputs.empty()) Broken("spec: accepted without a grid or an alphabet");
  } catch (const synth::SpecError& e) {
    if (e.json_path().empty() || e.json_path()[0] != '$') Broken(std::string("spec: an error without a JSON path: ") + e.what());
  } catch (const synth::UnreadableInput&) {
  }
}

void TestbedConfig(std::string_view data) {
  try {
    runtime::friction::ParseTestbedConfig(std::string(data));
  } catch (const runtime::friction::ConfigError& e) {
    if (e.what()[0] != '$') Broken(std::string("testbed config: an error without a JSON path: ") + e.what());
  }
}

void ControllerJson(std::string_view data) {
  const std::string text(data);
  try {
    if (runtime::ControllerMemory(text) > 1)
      ExpectRoundTrip(runtime::ParseMemoryControllerJson(text), runtime::MemoryControllerJson,
                      runtime::ParseMemoryControllerJson, "memory controller.json");
    else
      ExpectRoundTrip(runtime::ParseControllerJson(text), runtime::ControllerJson, runtime::ParseControllerJson,
                      "controller.json");
  } catch (const runtime::TableError&) {
  }
}

void ParseBinaryBothKinds(std::string_view data) {
  try {
    ExpectRoundTrip(runtime::ParseControllerBinary(data), runtime::ControllerBinary,
                    [](const std::string& bytes) { return runtime::ParseControllerBinary(bytes); }, "controller.qsct");
  } catch (const runtime::TableError&) {
  }
  try {
    ExpectRoundTrip(runtime::ParseMemoryControllerBinary(data), runtime::MemoryControllerBinary,
                    [](const std::string& bytes) { return runtime::ParseMemoryControllerBinary(bytes); },
                    "memory controller.qsct");
  } catch (const runtime::TableError&) {
  }
}

void ControllerBinary(std::string_view data) {
  ParseBinaryBothKinds(data);
  // A mutated file almost never keeps a valid checksum; resealing it lets the mutations reach
  // the fields behind the checksum test.
  if (data.size() < 8) return;
  std::string resealed(data);
  const std::uint64_t sum = runtime::qsct::Fnv1a(data.substr(0, data.size() - 8));
  for (int k = 0; k < 8; ++k) resealed[data.size() - 8 + k] = static_cast<char>(sum >> (8 * k) & 0xff);
  ParseBinaryBothKinds(resealed);
}

CertifyOutcome CertifyEdited(std::string_view data) {
  const CertifyFixture& f = Fixture();
  runtime::ControllerTable table = f.table;
  const std::uint32_t inputs = static_cast<std::uint32_t>(f.spec.inputs.size());
  const synth::Grid& grid = f.abstraction.grid();
  // Four bytes an edit: what, which entry (or K cell), and a value.
  for (std::size_t at = 0; at + 4 <= data.size() && at < 4 * 64; at += 4) {
    const auto byte = [&](std::size_t k) { return static_cast<std::uint8_t>(data[at + k]); };
    const std::uint32_t which = std::uint32_t{byte(1)} << 8 | byte(2);
    const std::uint8_t value = byte(3);
    switch (byte(0) % 4) {
      case 0:
        if (!table.empty()) table.set_input(which % table.size(), value % inputs);
        break;
      case 1:
        if (!table.empty()) {
          const std::size_t drop = which % table.size();
          std::size_t i = 0;
          table.KeepIf([&](std::size_t) { return i++ != drop; });
        }
        break;
      case 2: {
        const synth::CellIndex cell = grid.Index(which % grid.size());
        const std::vector<std::int64_t> c(cell.begin(), cell.end());
        if (table.Find(c) == runtime::ControllerTable::kNotFound) {
          table.Add(c, value % inputs, value / inputs % 8);
          table.SortCells();
        }
        break;
      }
      default:
        if (!table.empty())
          table.set_steps(which % table.size(), value == 255 ? std::nullopt : std::optional<std::uint32_t>(value % 8));
    }
  }
  return {synth::Certify(f.spec, table).ok, SoundByAbstraction(f, table)};
}

void Certify(std::string_view data) {
  const CertifyOutcome outcome = CertifyEdited(data);
  if (outcome.certified && !outcome.sound) Broken("certify accepted a table that the exact abstraction shows unsound");
}

const std::vector<Target>& Targets() {
  static const std::vector<Target> targets = {{"spec", Spec},
                                              {"testbed_config", TestbedConfig},
                                              {"controller_json", ControllerJson},
                                              {"controller_binary", ControllerBinary},
                                              {"certify", Certify}};
  return targets;
}

}  // namespace qsc::fuzz
