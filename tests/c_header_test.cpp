#include "qsc/synth/c_header.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "qsc/runtime/quantizer.hpp"
#include "qsc/synth/synthesis.hpp"
#include "test_support.hpp"

namespace qsc::synth {
namespace {

namespace fs = std::filesystem;

int Shell(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

runtime::ControllerTable Table(const std::string& spec_file) {
  return Synthesize(ReadSpec(fs::path(QSC_SOURCE_DIR) / "specs" / spec_file), testing::WithoutCertificate()).table;
}

// The header compiles warning-free as strict C99 and as C++, for 1-D, 2-D, 3-D tables.
TEST(ControllerHeader, CompilesAsStrictC99AndCpp) {
  const fs::path dir = fs::temp_directory_path() / ("qsc_header_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  for (const char* spec : {"scalar_unstable.json", "canon_unstable.json", "canon3.json", "two_input.json"}) {
    SCOPED_TRACE(spec);
    std::ofstream(dir / "controller.h") << ControllerHeader(Table(spec), "controller.qsct");
    std::ofstream(dir / "use.c") << "#include \"controller.h\"\nint main(void) { double x[QSC_N] = {0};\n"
                                    "  return qsc_lookup(x) < -2 || qsc_input(0) == 0; }\n";
    fs::copy_file(dir / "use.c", dir / "use.cpp", fs::copy_options::overwrite_existing);
    EXPECT_EQ(Shell("cc -std=c99 -Wall -Wextra -Werror -pedantic " + (dir / "use.c").string() + " -lm -o " +
                    (dir / "use_c").string()),
              0);
    EXPECT_EQ(Shell("c++ -Wall -Wextra -Werror " + (dir / "use.cpp").string() + " -o " + (dir / "use_cpp").string()), 0);
    EXPECT_EQ(Shell((dir / "use_c").string()), 0);
  }
  fs::remove_all(dir);
}

TEST(ControllerHeader, RefersToTheBinaryTableWhenTooLarge) {
  runtime::ControllerTable table = Table("scalar_unstable.json");
  table.Add(std::vector<std::int64_t>{static_cast<std::int64_t>(kMaxInlineCells) * 2}, 0, 0);
  const std::string header = ControllerHeader(table, "controller.qsct");
  EXPECT_NE(header.find("#define QSC_TABLE_INLINE 0"), std::string::npos);
  EXPECT_NE(header.find("controller.qsct"), std::string::npos);
  EXPECT_EQ(header.find("qsc_table["), std::string::npos);
}

// The shipped C example (built from the generated header) agrees with the runtime's lookup on
// random states, states on cell faces and states outside the basin.
TEST(ControllerHeader, EmbeddedExampleAgreesWithRuntimeLookup) {
  const runtime::ControllerTable table = Table("canon_unstable.json");
  const runtime::Quantizer quantizer(table.step, table.offset);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> coordinate(-2.5, 2.5);
  std::vector<std::array<double, 2>> states;
  for (int i = 0; i < 2000; ++i) states.push_back({coordinate(rng), coordinate(rng)});
  for (int k = -9; k <= 9; ++k) states.push_back({0.25 * k - 0.125, 0.25 * k + 0.125});  // lower faces
  const fs::path input = fs::temp_directory_path() / ("qsc_states_" + std::to_string(::getpid()));
  {
    std::ofstream out(input);
    out.precision(17);
    for (const auto& s : states) out << s[0] << " " << s[1] << "\n";
  }
  FILE* pipe = popen((std::string(QSC_EMBEDDED_EXE) + " < " + input.string()).c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  std::array<char, 4096> buffer;
  while (std::size_t n = fread(buffer.data(), 1, buffer.size(), pipe)) output.append(buffer.data(), n);
  ASSERT_EQ(pclose(pipe), 0);
  fs::remove(input);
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

}  // namespace
}  // namespace qsc::synth
