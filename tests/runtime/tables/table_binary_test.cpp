#include "qsc/runtime/tables/table_binary.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "qsc/synth/pipeline/synthesis.hpp"
#include "table_expectations.hpp"
#include "test_support.hpp"

namespace qsc::runtime {
namespace {

ControllerTable Synthesized(const std::string& spec) {
  return synth::Synthesize(synth::ReadSpec(std::string(QSC_SOURCE_DIR) + "/specs/" + spec),
                           synth::testing::WithoutCertificate())
      .table;
}

TEST(ControllerBinary, JsonAndBinaryGiveTheSameTable) {
  for (const char* spec : {"canon_unstable.json", "canon3.json", "two_input.json", "double_integrator.json"}) {
    SCOPED_TRACE(spec);
    const ControllerTable table = Synthesized(spec);
    synth::testing::ExpectSameTable(ParseControllerBinary(ControllerBinary(table)), ParseControllerJson(ControllerJson(table)));
  }
}

// The engine's tables carry nearest doubles (decimal steps and offsets, fractions, inputs).
TEST(ControllerBinary, SynthesizedTablesPassTheExactFieldCheck) {
  for (const char* spec : {"canon_unstable.json", "canon3.json", "two_input.json", "double_integrator.json",
                           "scalar_unstable.json"}) {
    SCOPED_TRACE(spec);
    EXPECT_NO_THROW(CheckExactFields(Synthesized(spec)));
  }
}

TEST(ControllerBinary, RejectsDoublesThatDisagreeWithTheirExactText) {
  ControllerTable table = Synthesized("canon_unstable.json");
  table.inputs[3][0] += 0.5;
  try {
    ParseControllerBinary(ControllerBinary(table));
    FAIL() << "accepted";
  } catch (const TableError& e) {
    EXPECT_NE(std::string(e.what()).find("$.inputs[3][0]: "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("(inputs_exact[3][0])"), std::string::npos) << e.what();
  }
  table = Synthesized("canon_unstable.json");
  table.step_exact[1] = "1/8";
  EXPECT_THROW(ParseControllerBinary(ControllerBinary(table)), TableError);
}

TEST(ControllerBinary, SparseLayoutAndSentinelsRoundTrip) {
  ControllerTable table = Synthesized("scalar_unstable.json");
  table.set_input(table.size() - 1, -1);
  table.set_steps(table.size() - 1, std::nullopt);
  table.Add(std::vector<std::int64_t>{100000}, 3, 70000);  // far cell: sparse layout, 4-byte values
  const ControllerTable back = ParseControllerBinary(ControllerBinary(table));
  synth::testing::ExpectSameTable(back, table);
}

TEST(ControllerBinary, RejectsCorruptedAndTruncatedFiles) {
  const std::string bytes = ControllerBinary(Synthesized("canon_unstable.json"));
  EXPECT_THROW(ParseControllerBinary(bytes.substr(0, bytes.size() - 1)), TableError);
  EXPECT_THROW(ParseControllerBinary(bytes.substr(0, 7)), TableError);
  EXPECT_THROW(ParseControllerBinary(""), TableError);
  for (std::size_t at : {std::size_t{5}, bytes.size() / 2, bytes.size() - 3}) {
    std::string corrupted = bytes;
    corrupted[at] = static_cast<char>(corrupted[at] ^ 0x40);
    EXPECT_THROW(ParseControllerBinary(corrupted), TableError) << at;
  }
}

// A header that claims a huge alphabet, with a valid checksum, is refused before allocating.
TEST(ControllerBinary, RefusesDimensionsTheFileCannotHold) {
  std::string bytes = ControllerBinary(Synthesized("canon_unstable.json"));
  const std::uint32_t huge = 1u << 20;
  std::memcpy(&bytes[16], &huge, 4);  // the inputs count
  EXPECT_THROW(ParseControllerBinary(synth::testing::Resealed(bytes)), TableError);
}

// The checksum is the published 64-bit FNV-1a of every byte before it, so that any FNV-1a
// library can check a file.
TEST(ControllerBinary, ChecksumIsTheStandardFnv1a) {
  using synth::testing::Fnv1a64;
  EXPECT_EQ(Fnv1a64(""), 0xcbf29ce484222325ull);  // the published test vectors
  EXPECT_EQ(Fnv1a64("a"), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(Fnv1a64("foobar"), 0x85944171f73967e8ull);
  const std::string bytes = ControllerBinary(Synthesized("canon_unstable.json"));
  std::uint64_t stored = 0;
  std::memcpy(&stored, &bytes[bytes.size() - 8], 8);
  EXPECT_EQ(stored, Fnv1a64(std::string_view(bytes).substr(0, bytes.size() - 8)));
}

TEST(ReadController, DetectsTheFormat) {
  const ControllerTable table = Synthesized("canon_unstable.json");
  const auto dir = std::filesystem::temp_directory_path();
  const auto json = dir / ("qsc_rc_" + std::to_string(::getpid()) + ".json");
  const auto binary = dir / ("qsc_rc_" + std::to_string(::getpid()) + ".qsct");
  std::ofstream(json) << ControllerJson(table);
  std::ofstream(binary, std::ios::binary) << ControllerBinary(table);
  synth::testing::ExpectSameTable(ReadController(json), ReadController(binary));
  std::filesystem::remove(json);
  std::filesystem::remove(binary);
  EXPECT_THROW(ReadController(dir / "does_not_exist.qsct"), TableUnreadable);
}

}  // namespace
}  // namespace qsc::runtime
