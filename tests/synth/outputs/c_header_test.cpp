#include "qsc/synth/outputs/c_header.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include "memory_table_builder.hpp"
#include "qsc/runtime/quantizer/quantizer.hpp"
#include "qsc/synth/model/exact.hpp"
#include "qsc/synth/pipeline/synthesis.hpp"
#include "test_support.hpp"

namespace qsc::synth {
namespace {

namespace fs = std::filesystem;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMax = std::numeric_limits<double>::max();

int Shell(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

runtime::ControllerTable Table(const std::string& spec_file) {
  return Synthesize(ReadSpec(fs::path(QSC_SOURCE_DIR) / "specs" / spec_file), testing::WithoutCertificate()).table;
}

// A scratch directory per test, removed at the end.
class ScratchDir {
 public:
  ScratchDir() : path_(fs::temp_directory_path() / ("qsc_header_" + std::to_string(::getpid()) + "_" +
                                                    ::testing::UnitTest::GetInstance()->current_test_info()->name())) {
    fs::create_directories(path_);
  }
  ~ScratchDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

fs::path Executable(const ScratchDir& dir, const std::string& name) { return dir.path() / fs::path(name).stem(); }

// Writes `header` as controller.h and `source` as `name` beside it, and compiles the source
// warning-free with nothing linked: strict C99 for a .c file, C++17 otherwise. The compiler's
// exit status; the executable is Executable(dir, name).
int CompileAgainst(const ScratchDir& dir, const std::string& header, const std::string& name, const std::string& source) {
  std::ofstream(dir.path() / "controller.h") << header;
  std::ofstream(dir.path() / name) << source;
  const std::string compiler = fs::path(name).extension() == ".c" ? "cc -std=c99" : "c++ -std=c++17";
  return Shell(compiler + " -Wall -Wextra -Werror -pedantic " + (dir.path() / name).string() + " -o " +
               Executable(dir, name).string());
}

// Writes the header of `table` and builds examples/embedded_lookup/main.c against it as strict
// C99, without -lm; returns the executable.
fs::path BuildExample(const runtime::ControllerTable& table, const ScratchDir& dir) {
  std::ofstream(dir.path() / "controller.h") << ControllerHeader(table, "controller.qsct");
  const fs::path exe = dir.path() / "lookup";
  EXPECT_EQ(Shell("cc -std=c99 -Wall -Wextra -Werror -pedantic -I " + dir.path().string() + " " + QSC_SOURCE_DIR +
                  "/examples/embedded_lookup/main.c -o " + exe.string()),
            0);
  return exe;
}

// Runs `command` with `input` on stdin; its output.
std::string RunOutput(const std::string& command, const std::string& input, const ScratchDir& dir) {
  const fs::path in = dir.path() / "input.txt";
  std::ofstream(in) << input;
  FILE* pipe = popen((command + " < " + in.string()).c_str(), "r");
  EXPECT_NE(pipe, nullptr);
  std::string output;
  std::array<char, 4096> buffer;
  while (std::size_t n = fread(buffer.data(), 1, buffer.size(), pipe)) output.append(buffer.data(), n);
  EXPECT_EQ(pclose(pipe), 0);
  return output;
}

// The first field of each output line.
std::vector<long long> RunLines(const std::string& command, const std::string& input, const ScratchDir& dir) {
  std::vector<long long> first;
  std::istringstream lines(RunOutput(command, input, dir));
  for (std::string line; std::getline(lines, line);) first.push_back(std::stoll(line));
  return first;
}

// The reference quantizer, written without the header: floor((x − o)/Δ + 1/2) on the exact
// dyadic value of x; nullopt for NaN and ±inf.
std::optional<std::int64_t> ExactCell(double x, const Rational& step, const Rational& offset) {
  if (!std::isfinite(x)) return std::nullopt;
  const Rational q = (Rational(x) - offset) / step + Rational(1, 2);
  const Integer k = Floor(q);
  if (!k.fits_slong_p()) return std::nullopt;
  return k.get_si();
}

struct Grid {
  std::vector<std::string> step, offset;  // exact text
  std::vector<std::int64_t> lower, upper;
};

// The table of `grid` whose cell with row-major box id c has input c (so a lookup names its cell),
// except every seventh cell, left out of the basin.
runtime::ControllerTable NumberedTable(const Grid& grid) {
  runtime::ControllerTable table;
  table.spec_name = "numbered";
  table.objective = "invariance";
  const std::size_t n = grid.step.size();
  for (std::size_t i = 0; i < n; ++i) {
    table.step_exact.push_back(grid.step[i]);
    table.offset_exact.push_back(grid.offset[i]);
    table.step.push_back(ToDouble(*ParseRational(grid.step[i])));
    table.offset.push_back(ToDouble(*ParseRational(grid.offset[i])));
  }
  std::vector<std::int64_t> cell = grid.lower;
  for (std::int32_t id = 0;; ++id) {
    table.inputs.push_back({static_cast<double>(id)});
    table.inputs_exact.push_back({std::to_string(id)});
    if (id % 7 != 3) table.Add(cell, id, 0);
    std::size_t i = n;
    while (i-- > 0 && cell[i] == grid.upper[i]) cell[i] = grid.lower[i];
    if (i == static_cast<std::size_t>(-1)) break;
    ++cell[i];
  }
  return table;
}

// The expected lookup of state x: the input of its exact cell, -1 outside the table.
long long ExpectedLookup(const runtime::ControllerTable& table, const std::vector<double>& x) {
  std::vector<std::int64_t> cell;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const auto k = ExactCell(x[i], *ParseRational(table.step_exact[i]), *ParseRational(table.offset_exact[i]));
    if (!k) return -1;
    cell.push_back(*k);
  }
  const std::size_t e = table.Find(cell);
  return e == runtime::ControllerTable::kNotFound ? -1 : table.input(e) < 0 ? -2 : table.input(e);
}

// Doubles on and next to the faces of cells lower - 2 .. upper + 3 of one axis: the nearest
// double to each face, ±1 and ±2 ulp, clamped to ±DBL_MAX; then NaN, ±inf, ±DBL_MAX, ±0.
std::vector<double> FacePoints(const Grid& grid, std::size_t axis) {
  const Rational step = *ParseRational(grid.step[axis]), offset = *ParseRational(grid.offset[axis]);
  std::vector<double> points;
  for (std::int64_t k = grid.lower[axis] - 2; k <= grid.upper[axis] + 3; ++k) {
    const Rational face = offset + (Rational(static_cast<long>(k)) - Rational(1, 2)) * step;
    const double f = face > Rational(kMax) ? kMax : face < Rational(-kMax) ? -kMax : ToDouble(face);
    double below = f, above = f;
    points.push_back(f);
    for (int ulp = 0; ulp < 2; ++ulp) {
      below = std::nextafter(below, -kInf);
      above = std::nextafter(above, kInf);
      points.push_back(below);
      points.push_back(above);
    }
  }
  for (double x : {std::numeric_limits<double>::quiet_NaN(), kInf, -kInf, kMax, -kMax, 0.0, -0.0}) points.push_back(x);
  return points;
}

std::string HexLine(const std::vector<double>& x) {
  std::ostringstream line;
  line << std::hexfloat;
  for (double v : x) line << v << " ";
  line << "\n";
  return line.str();
}

// Non-dyadic steps and offsets at scales 1e-9 .. 1e9, dyadic ones (faces exactly representable),
// subnormal faces, and faces beyond the double range.
std::vector<Grid> TestGrids() {
  return {{{"1/20"}, {"1/30"}, {-10}, {10}},
          {{"1/3"}, {"-3/7"}, {-7}, {8}},
          {{"0.1"}, {"0.05"}, {-12}, {9}},
          {{"1/3000000000"}, {"-1/7000000000"}, {-20}, {20}},
          {{"1e-9"}, {"3e-10"}, {-15}, {15}},
          {{"1000000000/3"}, {"2000000000/7"}, {1000}, {1020}},
          {{"1e9"}, {"0"}, {-6}, {6}},
          {{"1/4"}, {"1/8"}, {-9}, {9}},
          {{"1e-320"}, {"0"}, {-5}, {5}},
          {{"1e308"}, {"0"}, {-2}, {2}},
          {{"1/20", "1/3"}, {"1/30", "-3/7"}, {-4, -3}, {5, 4}}};
}

// The header's qsc_lookup agrees with the exact reference quantizer on and next to every face of
// the table's box (outer faces included: outside is -1), for NaN, ±inf and ±DBL_MAX.
TEST(ControllerHeader, LookupIsExactOnAndNextToEveryFace) {
  ScratchDir dir;
  std::size_t points = 0, disagreements = 0, outside = 0;
  for (const Grid& grid : TestGrids()) {
    SCOPED_TRACE(grid.step[0] + " " + grid.offset[0]);
    const runtime::ControllerTable table = NumberedTable(grid);
    const fs::path exe = BuildExample(table, dir);
    // Every face point on its axis, the other axes at every face point of theirs in turn.
    std::vector<std::vector<double>> states;
    const std::size_t n = grid.step.size();
    std::vector<std::vector<double>> axis_points;
    for (std::size_t i = 0; i < n; ++i) axis_points.push_back(FacePoints(grid, i));
    std::vector<std::size_t> pick(n, 0);
    for (;;) {
      std::vector<double> x;
      for (std::size_t i = 0; i < n; ++i) x.push_back(axis_points[i][pick[i]]);
      states.push_back(x);
      std::size_t i = n;
      while (i-- > 0 && pick[i] + 1 == axis_points[i].size()) pick[i] = 0;
      if (i == static_cast<std::size_t>(-1)) break;
      ++pick[i];
    }
    std::string input;
    for (const auto& x : states) input += HexLine(x);
    const std::vector<long long> got = RunLines(exe.string(), input, dir);
    ASSERT_EQ(got.size(), states.size());
    for (std::size_t s = 0; s < states.size(); ++s) {
      const long long expected = ExpectedLookup(table, states[s]);
      outside += expected == -1;
      if (got[s] != expected) {
        if (++disagreements <= 10) ADD_FAILURE() << HexLine(states[s]) << " header " << got[s] << ", exact " << expected;
      }
    }
    points += states.size();
  }
  EXPECT_EQ(disagreements, 0u) << "of " << points << " points";
  EXPECT_GT(points, 2000u);
  EXPECT_GT(outside, points / 10);  // the outer faces and holes are exercised
}

// qsc_lookup_cell takes the quantized symbol itself: the table's input in the basin, -1 anywhere
// else, including cell indices at the ends of the long long range.
TEST(ControllerHeader, LookupCellMatchesTheTable) {
  ScratchDir dir;
  const Grid grid{{"1/20", "1/3"}, {"1/30", "-3/7"}, {-4, -3}, {5, 4}};
  const runtime::ControllerTable table = NumberedTable(grid);
  const fs::path exe = BuildExample(table, dir);
  std::vector<std::vector<std::int64_t>> cells;
  for (std::int64_t a = -6; a <= 7; ++a)
    for (std::int64_t b = -5; b <= 6; ++b) cells.push_back({a, b});
  constexpr std::int64_t kMin = std::numeric_limits<std::int64_t>::min(), kTop = std::numeric_limits<std::int64_t>::max();
  for (const std::vector<std::int64_t>& c : std::vector<std::vector<std::int64_t>>{{kMin, 0}, {kTop, 0}, {0, kMin}, {0, kTop}, {kTop, kMin}})
    cells.push_back(c);
  std::string input;
  for (const auto& c : cells) input += std::to_string(c[0]) + " " + std::to_string(c[1]) + "\n";
  const std::vector<long long> got = RunLines(exe.string() + " --cells", input, dir);
  ASSERT_EQ(got.size(), cells.size());
  std::size_t found = 0;
  for (std::size_t s = 0; s < cells.size(); ++s) {
    const std::size_t e = table.Find(cells[s]);
    EXPECT_EQ(got[s], e == runtime::ControllerTable::kNotFound ? -1 : table.input(e)) << cells[s][0] << " " << cells[s][1];
    found += e != runtime::ControllerTable::kNotFound;
  }
  EXPECT_EQ(found, table.size());
}

// With an empty basin the header still defines both lookups, and they return -1 for everything.
TEST(ControllerHeader, EmptyTableCompilesAndFindsNothing) {
  ScratchDir dir;
  runtime::ControllerTable table = NumberedTable({{"1/20", "1/3"}, {"1/30", "-3/7"}, {0, 0}, {1, 1}});
  table.KeepIf([](std::size_t) { return false; });
  ASSERT_TRUE(table.empty());
  const fs::path exe = BuildExample(table, dir);
  EXPECT_EQ(RunLines(exe.string(), "0 0\n0.05 0.3333\nnan inf\n", dir), (std::vector<long long>{-1, -1, -1}));
  EXPECT_EQ(RunLines(exe.string() + " --cells", "0 0\n1 1\n", dir), (std::vector<long long>{-1, -1}));
}

// A reach table holds cells that need no input (in H, no input keeps x+ = 2x + u in the basin:
// input -1): the header gives them -2, both by cell and by state (at the cell centres).
TEST(ControllerHeader, ReachTableGivesMinusTwoInsideH) {
  ScratchDir dir;
  const runtime::ControllerTable table = Synthesize(ParseSpec(R"({"qsc": 1, "name": "reach_doubling",
     "system": {"A": [[2]], "B": [[1]]}, "input": {"values": [[0], ["1/4"], ["-1/4"]]},
     "output": {"step": ["1/4"], "offset": ["1/3"]},
     "sets": {"K": {"hypercube": 2.125}, "H": {"hypercube": 0.875}}, "synthesis": {"objective": "reach"}})"),
                                                    testing::WithoutCertificate()).table;
  const fs::path exe = BuildExample(table, dir);
  const runtime::CellBox box = table.Bounds();
  std::string cells, states;
  std::vector<long long> by_cell, by_state;
  std::size_t no_input = 0;
  for (std::int64_t k = box.lower[0] - 2; k <= box.upper[0] + 2; ++k) {
    const std::size_t e = table.Find(std::vector<std::int64_t>{k});
    by_cell.push_back(e == runtime::ControllerTable::kNotFound ? -1 : table.input(e) < 0 ? -2 : table.input(e));
    no_input += by_cell.back() == -2;
    cells += std::to_string(k) + "\n";
    const std::vector<double> centre{ToDouble(Rational(1, 3) + Rational(static_cast<long>(k), 4))};
    states += HexLine(centre);
    by_state.push_back(ExpectedLookup(table, centre));
  }
  EXPECT_GE(no_input, 2u);
  EXPECT_EQ(by_state, by_cell);
  EXPECT_EQ(RunLines(exe.string() + " --cells", cells, dir), by_cell);
  EXPECT_EQ(RunLines(exe.string(), states, dir), by_state);
}

// The header compiles warning-free as strict C99 and as C++17, for 1-D, 2-D, 3-D tables, with
// nothing linked.
TEST(ControllerHeader, CompilesAsStrictC99AndCpp) {
  ScratchDir dir;
  for (const char* spec : {"scalar_unstable.json", "canon_unstable.json", "canon3.json", "two_input.json"}) {
    SCOPED_TRACE(spec);
    const std::string header = ControllerHeader(Table(spec), "controller.qsct");
    const std::string source = "#include \"controller.h\"\nint main(void) { double x[QSC_N] = {0};\n"
                               "  return qsc_lookup(x) < -2 || qsc_input(0) == 0; }\n";
    EXPECT_EQ(CompileAgainst(dir, header, "use_cpp.cpp", source), 0);
    EXPECT_EQ(CompileAgainst(dir, header, "use_c.c", source), 0);
    EXPECT_EQ(Shell((dir.path() / "use_c").string()), 0);
  }
}

// Too large a box for the table, but few faces: the header keeps the exact qsc_cell, names the
// .qsct file, defines no lookup, and compiles; qsc_cell agrees with the reference quantizer.
TEST(ControllerHeader, LargeBoxKeepsTheExactQuantizer) {
  ScratchDir dir;
  runtime::ControllerTable table = NumberedTable({{"1/20", "1/3"}, {"1/30", "-3/7"}, {0, 0}, {0, 0}});
  table.Add(std::vector<std::int64_t>{2100, 2100}, 0, 0);  // 2101^2 cells > kMaxInlineCells
  const std::string header = ControllerHeader(table, "controller.qsct");
  EXPECT_NE(header.find("#define QSC_TABLE_INLINE 0"), std::string::npos);
  EXPECT_NE(header.find("controller.qsct"), std::string::npos);
  EXPECT_EQ(header.find("qsc_table["), std::string::npos);
  EXPECT_EQ(header.find("qsc_lookup"), std::string::npos);
  ASSERT_EQ(CompileAgainst(dir, header, "cell.c",
                           "#include <stdio.h>\n#include \"controller.h\"\n"
                           "int main(void) { double x[QSC_N]; long long c[QSC_N];\n"
                           "  while (scanf(\"%lf %lf\", &x[0], &x[1]) == 2) {\n"
                           "    if (qsc_cell(x, c) < 0) printf(\"-1\\n\"); else printf(\"%lld %lld\\n\", c[0], c[1]); }\n"
                           "  return 0; }\n"),
            0);
  const fs::path exe = Executable(dir, "cell.c");
  const Grid grid{{"1/20", "1/3"}, {"1/30", "-3/7"}, {0, 0}, {2100, 2100}};
  const std::vector<double> first = FacePoints(grid, 0), second = FacePoints(grid, 1);
  std::mt19937 rng(7);
  std::string input;
  std::vector<std::string> expected;
  for (int s = 0; s < 3000; ++s) {
    const double x0 = first[rng() % first.size()], x1 = second[rng() % second.size()];
    input += HexLine({x0, x1});
    const auto c0 = ExactCell(x0, Rational(1, 20), Rational(1, 30)), c1 = ExactCell(x1, Rational(1, 3), Rational(-3, 7));
    const bool inside = c0 && c1 && *c0 >= 0 && *c0 <= 2100 && *c1 >= 0 && *c1 <= 2100;
    expected.push_back(inside ? std::to_string(*c0) + " " + std::to_string(*c1) : "-1");
  }
  std::istringstream got(RunOutput(exe.string(), input, dir));
  std::size_t lines = 0, disagreements = 0;
  for (std::string line; std::getline(got, line) && lines < expected.size(); ++lines) disagreements += line != expected[lines];
  EXPECT_EQ(lines, expected.size());
  EXPECT_EQ(disagreements, 0u);
}

// Too many faces as well (a 1-D box of 2^23 cells): grid and alphabet only, still compiling.
TEST(ControllerHeader, RefersToTheBinaryTableWhenTooLarge) {
  ScratchDir dir;
  runtime::ControllerTable table = Table("scalar_unstable.json");
  table.Add(std::vector<std::int64_t>{static_cast<std::int64_t>(kMaxInlineCells) * 2}, 0, 0);
  const std::string header = ControllerHeader(table, "controller.qsct");
  EXPECT_NE(header.find("#define QSC_TABLE_INLINE 0"), std::string::npos);
  EXPECT_NE(header.find("controller.qsct"), std::string::npos);
  EXPECT_EQ(header.find("qsc_table["), std::string::npos);
  EXPECT_EQ(header.find("qsc_cell"), std::string::npos);
  EXPECT_LT(header.size(), 10000u);
  ASSERT_EQ(CompileAgainst(dir, header, "use.c", "#include \"controller.h\"\nint main(void) { return qsc_input(0)[0] != qsc_alphabet[0][0]; }\n"), 0);
  EXPECT_EQ(Shell(Executable(dir, "use.c").string()), 0);
}

// The table without its exact grid cannot give an exact header.
TEST(ControllerHeader, RejectsATableWithoutExactGrid) {
  runtime::ControllerTable table = Table("scalar_unstable.json");
  table.offset_exact.clear();
  EXPECT_THROW(ControllerHeader(table, "controller.qsct"), std::invalid_argument);
}

// The shipped C example (built from the generated header) agrees with the runtime's lookup on
// random states, states on cell faces and states outside the basin.
TEST(ControllerHeader, EmbeddedExampleAgreesWithRuntimeLookup) {
  ScratchDir dir;
  const runtime::ControllerTable table = Table("canon_unstable.json");
  const runtime::Quantizer quantizer(table.step, table.offset);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> coordinate(-2.5, 2.5);
  std::vector<std::array<double, 2>> states;
  for (int i = 0; i < 2000; ++i) states.push_back({coordinate(rng), coordinate(rng)});
  for (int k = -9; k <= 9; ++k) states.push_back({0.25 * k - 0.125, 0.25 * k + 0.125});  // lower faces
  std::string input;
  for (const auto& s : states) input += HexLine({s[0], s[1]});
  const std::string output = RunOutput(QSC_EMBEDDED_EXE, input, dir);
  std::istringstream lines(output);
  std::string line;
  std::size_t i = 0, inside = 0;
  for (; std::getline(lines, line) && i < states.size(); ++i) {
    const std::size_t entry = table.Find(quantizer.Cell({states[i][0], states[i][1]}));
    std::istringstream fields(line);
    int index;
    fields >> index;
    ASSERT_EQ(index, entry != runtime::ControllerTable::kNotFound ? table.input(entry) : -1) << states[i][0] << " " << states[i][1];
    if (index >= 0) {
      double u;
      fields >> u;
      EXPECT_EQ(u, table.inputs[index][0]);
      ++inside;
    }
  }
  EXPECT_EQ(i, states.size());
  EXPECT_GT(inside, 500u);
}

// ---------------------------------------------------------------- memory tables

// A driver of the machine, strict C99: per line "r" resets, else a cell of QSC_N indices is
// stepped, printing qsc_step's value and, for an input, its first component (hexadecimal).
constexpr const char* kMachineDriver = R"(#include <stdio.h>
#include "controller.h"
int main(void) {
  qsc_state s;
  long long cell[QSC_N];
  char word[32];
  int i;
  qsc_reset(&s);
  while (scanf("%31s", word) == 1) {
    if (word[0] == 'r') {
      qsc_reset(&s);
      continue;
    }
    if (sscanf(word, "%lld", &cell[0]) != 1) return 1;
    for (i = 1; i < QSC_N; ++i)
      if (scanf("%lld", &cell[i]) != 1) return 1;
    {
      const int u = qsc_step(&s, cell);
      if (u >= 0) printf("%d %a\n", u, qsc_input(u)[0]); else printf("%d\n", u);
    }
  }
  return 0;
}
)";

// Writes the memory header of `table` and builds the driver against it (strict C99, nothing
// linked); returns the executable.
fs::path BuildMachine(const runtime::MemoryTable& table, const ScratchDir& dir) {
  EXPECT_EQ(CompileAgainst(dir, MemoryControllerHeader(table, "controller.qsct"), "machine.c", kMachineDriver), 0);
  return Executable(dir, "machine.c");
}

std::string CellLine(const std::vector<std::int64_t>& cell) {
  std::string line;
  for (std::int64_t k : cell) line += std::to_string(k) + " ";
  return line + "\n";
}

// Random walks (fixed seed) through the machine: mostly along its next entries, sometimes to a
// cell near or far outside the table. Each step's expected value follows MemoryTable's Start,
// Next and input: the input (-2 for none), or -1 when there is no node, and then -1 until the
// reset that starts the next walk.
void ExpectWalksAgree(const runtime::MemoryTable& table, unsigned seed) {
  ScratchDir dir;
  const fs::path exe = BuildMachine(table, dir);
  const std::size_t n = table.step.size();
  std::vector<std::int64_t> observed;
  std::vector<std::uint32_t> starts;
  for (std::uint32_t v = 0; v < table.nodes.size(); ++v) {
    const auto& node = table.nodes[v];
    observed.insert(observed.end(), node.cells.end() - static_cast<std::ptrdiff_t>(n), node.cells.end());
    if (node.cells.size() == n) starts.push_back(v);
  }
  const runtime::CellBox box = runtime::BoundsOf(observed, n);
  ASSERT_FALSE(starts.empty());
  std::mt19937 rng(seed);
  constexpr std::int64_t kMin = std::numeric_limits<std::int64_t>::min(), kTop = std::numeric_limits<std::int64_t>::max();
  auto any_cell = [&] {  // in the box grown by two cells, or at an end of the int64 range
    std::vector<std::int64_t> cell(n);
    for (std::size_t i = 0; i < n; ++i)
      cell[i] = rng() % 16 == 0 ? (rng() % 2 ? kMin : kTop)
                                : box.lower[i] - 2 + static_cast<std::int64_t>(rng() % (box.extent(i) + 4));
    return cell;
  };
  std::string input;
  std::vector<long long> expected;
  std::size_t steps = 0, errors = 0, no_input = 0;
  for (int walk = 0; walk < 300; ++walk) {
    input += "r\n";
    std::uint32_t node = runtime::MemoryTable::kNone;
    bool failed = false;
    int after_failure = 0;
    std::vector<std::int64_t> cell = rng() % 8 ? table.nodes[starts[rng() % starts.size()]].cells : any_cell();
    for (int t = 0; t < 40; ++t) {
      input += CellLine(cell);
      if (!failed) node = t == 0 ? table.Start(cell) : table.Next(node, cell);
      failed = failed || node == runtime::MemoryTable::kNone;
      expected.push_back(failed ? -1 : table.nodes[node].input < 0 ? -2 : table.nodes[node].input);
      errors += failed;
      no_input += expected.back() == -2;
      ++steps;
      if (failed && ++after_failure > 3) break;
      // After a failure also cells of the table (node 0's next cells), which must not revive it.
      const auto& next = failed ? table.nodes[0].next : table.nodes[node].next;
      cell = !next.empty() && rng() % 12 ? next[rng() % next.size()].first : any_cell();
    }
  }
  const std::string output = RunOutput(exe.string(), input, dir);
  std::istringstream lines(output);
  std::size_t s = 0, disagreements = 0;
  for (std::string line; std::getline(lines, line) && s < expected.size(); ++s) {
    std::istringstream fields(line);
    long long got;
    fields >> got;
    std::string value;
    fields >> value;
    const bool same = got == expected[s] && (got < 0 ? value.empty() : std::strtod(value.c_str(), nullptr) == table.inputs[got][0]);
    if (!same && ++disagreements <= 10) ADD_FAILURE() << "step " << s << ": header " << line << ", table " << expected[s];
  }
  EXPECT_EQ(s, expected.size());
  EXPECT_EQ(disagreements, 0u) << "of " << steps << " steps";
  EXPECT_GT(errors, steps / 20);       // cells outside the table are exercised
  EXPECT_GT(steps - errors, 300u);     // and walks through the machine
  if (table.objective == "reach") EXPECT_GT(no_input, 0u);
}

TEST(MemoryControllerHeader, WalksAgreeWithTheTable) {
  const Spec scalar = ReadSpec(fs::path(QSC_SOURCE_DIR) / "specs" / "memory_scalar.json");
  const Spec velocity = ReadSpec(fs::path(QSC_SOURCE_DIR) / "specs" / "memory_coarse_velocity.json");
  unsigned seed = 11;
  for (const auto& [spec, memory] : std::vector<std::pair<Spec, unsigned>>{
           {scalar, 2}, {scalar, 3}, {velocity, 2}, {testing::MemoryScalarReach(), 2}}) {
    SCOPED_TRACE(spec.name + " at memory " + std::to_string(memory));
    ExpectWalksAgree(testing::ReferenceMemoryTable(spec, memory), seed++);
  }
  // The engine's table, as qsc-synth writes it.
  ExpectWalksAgree(Synthesize(scalar, testing::WithoutCertificate()).memory_table, seed);
}

// The memory header also compiles warning-free as C++17, and its qsc_cell is the exact quantizer
// over the box of the observed cells.
TEST(MemoryControllerHeader, CompilesAsCppWithTheExactQuantizer) {
  ScratchDir dir;
  const runtime::MemoryTable table =
      testing::ReferenceMemoryTable(ReadSpec(fs::path(QSC_SOURCE_DIR) / "specs" / "memory_coarse_velocity.json"), 2);
  const std::string header = MemoryControllerHeader(table, "controller.qsct");
  EXPECT_NE(header.find("#define QSC_TABLE_INLINE 1"), std::string::npos);
  EXPECT_NE(header.find("#define QSC_MEMORY 2"), std::string::npos);
  EXPECT_NE(header.find("static inline int qsc_cell("), std::string::npos);
  EXPECT_EQ(header.find("qsc_lookup"), std::string::npos);
  ASSERT_EQ(CompileAgainst(dir, header, "use.cpp",
                           "#include \"controller.h\"\nint main() {\n"
                           "  const double x[QSC_N] = {0.1, 0.2};\n  long long cell[QSC_N];\n"
                           "  qsc_state s;\n  qsc_reset(&s);\n"
                           "  if (qsc_cell(x, cell) != 0 || cell[0] != 0 || cell[1] != 0) return 1;\n"
                           "  const int u = qsc_step(&s, cell);\n  return u < 0 || qsc_input(u) == 0;\n}\n"),
            0);
  EXPECT_EQ(Shell(Executable(dir, "use.cpp").string()), 0);
  ASSERT_NE(table.Start(std::vector<std::int64_t>{0, 0}), runtime::MemoryTable::kNone);
}

// Without nodes the header still defines the machine, and every step is -1.
TEST(MemoryControllerHeader, EmptyTableFindsNothing) {
  ScratchDir dir;
  runtime::MemoryTable table = testing::HandMemoryTable();
  table.nodes.clear();
  const fs::path exe = BuildMachine(table, dir);
  EXPECT_EQ(RunLines(exe.string(), "0\nr\n1\n", dir), (std::vector<long long>{-1, -1}));
}

// A machine of more than kMaxInlineCells nodes and next entries: grid and alphabet only, naming
// the .qsct file, still compiling.
TEST(MemoryControllerHeader, RefersToTheBinaryTableWhenTooLarge) {
  ScratchDir dir;
  runtime::MemoryTable table = testing::HandMemoryTable();
  auto& next = table.nodes[3].next;
  for (std::int64_t k = 0; k < static_cast<std::int64_t>(kMaxInlineCells); ++k) next.emplace_back(std::vector<std::int64_t>{k}, 0);
  const std::string header = MemoryControllerHeader(table, "controller.qsct");
  EXPECT_NE(header.find("#define QSC_TABLE_INLINE 0"), std::string::npos);
  EXPECT_NE(header.find("controller.qsct"), std::string::npos);
  EXPECT_EQ(header.find("qsc_step"), std::string::npos);
  EXPECT_LT(header.size(), 10000u);
  ASSERT_EQ(CompileAgainst(dir, header, "use.c", "#include \"controller.h\"\nint main(void) { return qsc_input(0)[0] != qsc_alphabet[0][0]; }\n"), 0);
  EXPECT_EQ(Shell(Executable(dir, "use.c").string()), 0);
}

}  // namespace
}  // namespace qsc::synth
