#include "qsc/runtime/reports/svg.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace qsc::runtime {
namespace {

TEST(XmlEscape, EscapesMarkup) { EXPECT_EQ(XmlEscape("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;"); }

// The plot is well-formed XML by xmllint, with labels escaped, for ordinary and degenerate data.
TEST(LinePlot, IsWellFormedSvg) {
  PlotOptions options{"title <&>", "x \"label\"", "y", 640, 400, {{"marker & co", 0.5, true}}, {}};
  const std::vector<std::vector<PlotSeries>> cases = {
      {{"a", {{0, 1}, {1, 2}, {2, 0.5}}}, {"b <2>", {{0.5, 1.5}}, "#ff0000", false, true}},
      {{"single point", {{3, 3}}}},
      {{"empty", {}}}};
  int index = 0;
  for (const auto& series : cases) {
    const std::string svg = LinePlot(options, series);
    const auto path = std::filesystem::temp_directory_path() / ("qsc_svg_test_" + std::to_string(index++) + ".svg");
    std::ofstream(path) << svg;
    EXPECT_EQ(std::system(("xmllint --noout " + path.string()).c_str()), 0) << svg;
    std::filesystem::remove(path);
  }
}

}  // namespace
}  // namespace qsc::runtime
