#include "qsc/runtime/reports/report_page.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace qsc::runtime {
namespace {

std::size_t Count(const std::string& text, const std::string& what) {
  std::size_t count = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++count;
  return count;
}

LinearSystem Square(double half) {
  LinearSystem s;
  s.name = "square <&>";
  s.A = {{1, 0}, {0, 1}};
  s.B = {{1}, {0}};
  s.step = {1, 1};
  s.offset = {0, 0};
  s.K = {{-half, -half}, {half, half}};
  s.H = {{-2, -2}, {2, 2}};
  s.J = {{-4, -4}, {4, 4}};
  return s;
}

ControllerTable Table(int half_cells) {
  ControllerTable t;
  t.step = {1, 1};
  t.offset = {0, 0};
  t.inputs = {{0}};
  for (int i = -half_cells; i <= half_cells; ++i)
    for (int j = -half_cells; j <= half_cells; ++j)
      t.Add(std::vector<std::int64_t>{i, j}, 0, static_cast<std::uint32_t>(std::max(std::abs(i), std::abs(j)) / 3));
  return t;
}

bool WellFormed(const std::string& xml) {
  const auto path = std::filesystem::temp_directory_path() / ("qsc_page_" + std::to_string(::getpid()) + ".xml");
  std::ofstream(path) << xml;
  const bool ok = std::system(("xmllint --noout " + path.string()).c_str()) == 0;
  std::filesystem::remove(path);
  return ok;
}

TEST(CellMapSvg, DrawsSmallTablesCellByCell) {
  const std::string svg = CellMapSvg(Square(10.5), Table(10), {}, {Trajectory{{0, 1}, {{0.0, 0.0}, {1.0, 2.0}}}});
  EXPECT_EQ(Count(svg, "<title>cell ["), 21u * 21u);
  EXPECT_TRUE(WellFormed(svg));
}

TEST(CellMapSvg, AggregatesLargeTablesIntoBlocks) {
  const std::string svg = CellMapSvg(Square(500.5), Table(500), {}, {});
  EXPECT_EQ(Count(svg, "<title>cell ["), 0u);
  EXPECT_LT(Count(svg, "<rect"), 50000u);  // 1001 x 1001 cells
  EXPECT_GT(Count(svg, "<rect"), 10000u);
  EXPECT_TRUE(WellFormed(svg));
}

// The worst steps of Table(10) are 10/3 = 3: one swatch per value, labelled, plus unbounded and
// the cells outside the basin; with 40 values, 12 swatches from the largest down.
TEST(CellMapSvg, HasAColourBarForSteps) {
  const std::string small = CellMapSvg(Square(10.5), Table(10), {}, {});
  for (const char* label : {">unbounded</text>", ">3</text>", ">2</text>", ">1</text>", ">0 (in H)</text>",
                            ">outside the basin</text>"})
    EXPECT_EQ(Count(small, label), 1u) << label;
  EXPECT_EQ(Count(small, ">4</text>"), 0u);
  const std::string large = CellMapSvg(Square(120.5), Table(120), {}, {});
  EXPECT_EQ(Count(large, ">40</text>"), 1u);
  EXPECT_EQ(Count(large, "stroke=\"#666666\" stroke-width=\"0.5\""), 12u + 3u);
  EXPECT_TRUE(WellFormed(large));
}

// One row (n = 1) is drawn as tall as a quarter of the plot, not one cell high; the caption speaks
// of runs only when runs are drawn.
TEST(CellMapSvg, DrawsOneDimensionAsABandAndCaptionsWhatIsDrawn) {
  LinearSystem line;
  line.A = {{2}};
  line.B = {{1}};
  line.step = {1};
  line.offset = {0};
  line.K = {{-20.5}, {20.5}};
  line.H = {{-2.5}, {2.5}};
  line.J = {{-1.5}, {1.5}};
  ControllerTable table;
  table.step = {1};
  table.offset = {0};
  table.inputs = {{0}};
  for (int i = -20; i <= 20; ++i) table.Add(std::vector<std::int64_t>{i}, 0, static_cast<std::uint32_t>(std::abs(i) / 4));
  const std::string svg = CellMapSvg(line, table, {}, {});
  const std::size_t at = svg.find("<title>cell [0]");
  ASSERT_NE(at, std::string::npos);
  const std::size_t height = svg.rfind("height=\"", at);
  EXPECT_GE(std::stod(svg.substr(height + 8)), 100.0);  // (520 − 100)/4 px
  EXPECT_EQ(svg.find("dots"), std::string::npos);
  const std::string with_runs = CellMapSvg(line, table, {}, {Trajectory{{0}, {{0.0}, {1.0}}}});
  EXPECT_NE(with_runs.find("closed-loop runs from their initial states (dots)"), std::string::npos);
  EXPECT_TRUE(WellFormed(svg));
}

TEST(HtmlPage, IsWellFormedAndEscapes) {
  const std::string page = HtmlPage("a <b> & c", HtmlTable({{"k<", "v&"}}) + CellMapSvg(Square(5.5), Table(5), {}, {}));
  EXPECT_NE(page.find("a &lt;b&gt; &amp; c"), std::string::npos);
  EXPECT_TRUE(WellFormed(page));
}

TEST(HtmlGrid, HasAHeaderRowAndEscapesCells) {
  const std::string grid = HtmlGrid({"", "a<b"}, {{"x", "1 & 2"}, {"y", "3"}});
  EXPECT_EQ(grid, "<table>\n<tr><th></th><th>a&lt;b</th></tr>\n<tr><td>x</td><td>1 &amp; 2</td></tr>\n"
                  "<tr><td>y</td><td>3</td></tr>\n</table>\n");
  EXPECT_TRUE(WellFormed(HtmlPage("grid", grid)));
}

}  // namespace
}  // namespace qsc::runtime
