// The fuzz targets outside libFuzzer: every kept input (fuzz/regressions/TARGET/, the findings of
// earlier fuzzing runs) and every shipped and broken spec replayed, and the certificate target
// on random edit sequences (fixed seed). A broken property aborts the test.

#include "targets.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

namespace qsc::fuzz {
namespace {

namespace fs = std::filesystem;

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void ReplayDirectory(const Target& target, const fs::path& dir, std::size_t& count) {
  if (!fs::is_directory(dir)) return;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    SCOPED_TRACE(entry.path().string());
    target.run(Slurp(entry.path()));
    ++count;
  }
}

const fs::path kSource = QSC_SOURCE_DIR;

TEST(FuzzTargets, KeptInputsReplayCleanly) {
  std::size_t count = 0;
  for (const Target& target : Targets()) {
    SCOPED_TRACE(target.name);
    ReplayDirectory(target, kSource / "fuzz" / "regressions" / target.name, count);
  }
  SUCCEED() << count << " kept inputs";
}

TEST(FuzzTargets, ShippedAndBrokenSpecsReadOrFailCleanly) {
  const Target& spec = Targets().front();
  ASSERT_STREQ(spec.name, "spec");
  std::size_t count = 0;
  for (const char* dir : {"specs", "specs/broken", "specs/bench"}) ReplayDirectory(spec, kSource / dir, count);
  EXPECT_GE(count, 40u);
}

// The oracle agrees on the engine's own table; random edits get refused, and none the exact
// abstraction shows unsound is certified.
TEST(FuzzTargets, CertificateNeverAcceptsAnUnsoundEditedTable) {
  const CertifyOutcome unedited = CertifyEdited("");
  EXPECT_TRUE(unedited.certified);
  EXPECT_TRUE(unedited.sound);
  std::mt19937 rng(20261216);
  int refused = 0, unsound = 0;
  for (int trial = 0; trial < 150; ++trial) {
    std::string edits(4 * (1 + rng() % 6), '\0');
    for (char& c : edits) c = static_cast<char>(rng());
    const CertifyOutcome outcome = CertifyEdited(edits);
    EXPECT_FALSE(outcome.certified && !outcome.sound) << "trial " << trial;
    refused += !outcome.certified;
    unsound += !outcome.sound;
  }
  EXPECT_GT(unsound, 10);
  EXPECT_GE(refused, unsound);
}

}  // namespace
}  // namespace qsc::fuzz
