#include "qsc/synth/outputs/report.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <regex>

#include "qsc/synth/memory/knowledge.hpp"
#include "test_support.hpp"

namespace qsc::synth {
namespace {

Spec Shipped(const std::string& name) { return ReadSpec(QSC_SOURCE_DIR "/specs/" + name + ".json"); }

std::size_t Count(const std::string& text, const std::string& what) {
  std::size_t count = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + what.size())) ++count;
  return count;
}

// The map's counts against two separate syntheses: the start cells in the basin at memory L
// (the first K-cell-count nodes) and the K cells in the basin at memory 1.
TEST(ReportJson, MemoryMapCountsMatchSeparateSyntheses) {
  for (const char* name : {"memory_scalar", "memory_coarse_velocity", "memory_position_only"}) {
    const Spec spec = Shipped(name);
    SynthesisOptions options = testing::WithoutCertificate();
    const SynthesisResult with_memory = Synthesize(spec, options);
    options.memory = 1;
    const SynthesisResult memoryless = Synthesize(spec, options);
    ASSERT_GT(with_memory.memory, 1u) << name;
    const std::uint32_t cells = memoryless.abstraction.cell_count();
    ASSERT_EQ(with_memory.windows.start_nodes, cells) << name;
    std::uint64_t both = 0, only_memory = 0, only_memoryless = 0;
    for (std::uint32_t c = 0; c < cells; ++c) {
      both += with_memory.fixpoint.basin[c] && memoryless.fixpoint.basin[c];
      only_memory += with_memory.fixpoint.basin[c] && !memoryless.fixpoint.basin[c];
      only_memoryless += !with_memory.fixpoint.basin[c] && memoryless.fixpoint.basin[c];
    }
    EXPECT_EQ(with_memory.memory_summary.memoryless_basin, memoryless.fixpoint.basin) << name;
    const nlohmann::json basin = nlohmann::json::parse(ReportJson(spec, with_memory))["basin"];
    EXPECT_EQ(basin["start_cells_memoryless_too"], both) << name;
    EXPECT_EQ(basin["start_cells_only_with_memory"], only_memory) << name;
    EXPECT_EQ(basin["start_cells_only_memoryless"], only_memoryless) << name;
    EXPECT_GT(only_memory, 0u) << name << ": memory wins on every shipped memory spec";
  }
}

// memory_coarse_velocity at memory 2: the map has one rectangle per K cell (7 × 3), and four
// knowledge polygons whose drawn vertices are the exact ones of their nodes' windows.
TEST(ReportHtml, DrawsTheMemoryMapAndKnowledgePolygons) {
  const Spec spec = Shipped("memory_coarse_velocity");
  const SynthesisResult result = Synthesize(spec, testing::WithoutCertificate());
  const std::string html = ReportHtml(spec, result);
  EXPECT_NE(html.find("Where memory 2 wins"), std::string::npos);
  EXPECT_EQ(Count(html, "]: 1 in neither</title>") + Count(html, "]: 1 only at memory 1</title>") +
                Count(html, "]: 1 only at memory 2</title>") + Count(html, "]: 1 in both</title>"),
            21u);  // one map cell each
  EXPECT_NE(html.find("in the basin only at memory 2 (13 cells)"), std::string::npos);
  const std::size_t knowledge = html.find("Knowledge of 4 controller nodes (windows of 2 cells)");
  ASSERT_NE(knowledge, std::string::npos);
  const std::string svg = html.substr(knowledge, html.find("</svg>", knowledge) - knowledge);
  EXPECT_EQ(Count(svg, "<polygon "), 4u);
  const std::regex title("node ([0-9]+): knowledge vertices([^<]*)</title>");
  std::size_t checked = 0;
  for (std::sregex_iterator it(svg.begin(), svg.end(), title), end; it != end; ++it, ++checked) {
    const std::uint32_t node = static_cast<std::uint32_t>(std::stoul((*it)[1]));
    ASSERT_LT(node, result.memory_table.nodes.size());  // a node of the machine table
    const runtime::MemoryNode& m = result.memory_table.nodes[node];
    ASSERT_EQ(m.cells.size(), 4u);  // a window of 2 cells
    const Window window{m.cells[0], m.cells[1], m.inputs[0], m.cells[2], m.cells[3]};
    std::string exact;
    const std::vector<RationalVector> vertices = PolygonVertices(WindowKnowledge(spec, window));
    for (const RationalVector& v : vertices) exact += " (" + ToString(v[0]) + ", " + ToString(v[1]) + ")";
    EXPECT_EQ((*it)[2], exact) << "node " << node;
    EXPECT_LE(PolygonArea(vertices), spec.step[0] * spec.step[1] / 2);
  }
  EXPECT_EQ(checked, 4u);
}

// Full-precision data (B[0] = 0.12500000000000003): the knowledge areas are fractions of 16 to 34
// digits; the panels print them as decimals (the exact value in the tooltip), each the area of
// the drawn polygon over the cell's, to the digits shown.
TEST(ReportHtml, KnowledgeAreasAreReadableDecimals) {
  const Spec spec = ReadSpec(QSC_SOURCE_DIR "/tests/data/memory_coarse_velocity_full_precision.json");
  const SynthesisResult result = Synthesize(spec, testing::WithoutCertificate());
  const std::string html = ReportHtml(spec, result);
  const std::regex panel("knowledge: (≈ )?([0-9.e+-]+) of the current cell's area<title>exactly ([0-9]+)/([0-9]+)</title>");
  std::size_t panels = 0;
  for (std::sregex_iterator it(html.begin(), html.end(), panel), end; it != end; ++it, ++panels) {
    const Rational exact(Integer((*it)[3].str()), Integer((*it)[4].str()));
    EXPECT_GT((*it)[4].str().size(), 15u);  // a long denominator: the case that was unreadable
    EXPECT_EQ((*it)[1].matched, true);      // not exactly its 4 digits
    EXPECT_NEAR(std::stod((*it)[2].str()), ToDouble(exact), 1e-4 * ToDouble(exact));
  }
  EXPECT_EQ(panels, 4u);
}

TEST(ReportHtml, DrawsTheMemoryMapAsAStripIn1D) {
  const Spec spec = Shipped("memory_scalar");
  const std::string html = ReportHtml(spec, Synthesize(spec, testing::WithoutCertificate()));
  EXPECT_EQ(Count(html, "]: 1 in neither</title>") + Count(html, "]: 1 only at memory 1</title>") +
                Count(html, "]: 1 only at memory 2</title>") + Count(html, "]: 1 in both</title>"),
            5u);  // one map cell each
  EXPECT_NE(html.find("Knowledge polygons are drawn for 2-D specs"), std::string::npos);
  EXPECT_EQ(html.find("<polygon "), std::string::npos);
}

// 501 cells along the axis are drawn in blocks of 3 (at most 200 per axis), each block's tooltip
// counting its cells by kind.
TEST(ReportHtml, DrawsLargeMemoryMapsInBlocks) {
  Spec spec = Shipped("memory_scalar");
  spec.K.lower[0] = Rational(-501, 2), spec.K.upper[0] = Rational(501, 2);
  const std::string html = ReportHtml(spec, Synthesize(spec, testing::WithoutCertificate()));
    EXPECT_EQ(Count(html, "<title>cells ["), 167u);
  EXPECT_NE(html.find("<title>cells [-250] to [-248]: 3 in neither</title>"), std::string::npos);
}

}  // namespace
}  // namespace qsc::synth
