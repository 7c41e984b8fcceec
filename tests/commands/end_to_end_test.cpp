// Runs the qsc-synth command on the shipped specs and on one broken spec per validation rule.

#include <gtest/gtest.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "memory_table_builder.hpp"
#include "qsc/runtime/base/atomic_write.hpp"
#include "qsc/runtime/tables/memory_table.hpp"
#include "qsc/runtime/tables/memory_table_binary.hpp"
#include "qsc/synth/model/spec.hpp"
#include "shell_command.hpp"

namespace {

namespace fs = std::filesystem;

using qsc::testing::CommandResult;

// stdout and stderr of `program args`.
CommandResult Execute(const std::string& args, const std::string& program = QSC_SYNTH_EXE) {
  return qsc::testing::RunShell(program + " " + args + " 2>&1");
}

std::string Slurp(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("qsc_e2e_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  return dir;
}

// synth on `spec` with H = [-h, h]^n (h a JSON number or an exact text such as "7/8"), the variant
// written to `dir`; `options` as on the command line.
CommandResult SynthWithH(const std::string& spec, const nlohmann::json& h, const fs::path& dir, const std::string& options) {
  nlohmann::json with_h = nlohmann::json::parse(Slurp(spec));
  with_h["sets"]["H"] = {{"hypercube", h}};
  const fs::path file = dir / "with_h.json";
  std::ofstream(file) << with_h.dump();
  return Execute("synth " + file.string() + " " + options + " -o " + (dir / "with_h").string());
}

const fs::path kSpecs = fs::path(QSC_SOURCE_DIR) / "specs";

// Problem specs (not the schema or the testbed config), memoryless and memory.
std::vector<fs::path> ShippedSpecs() {
  std::vector<fs::path> specs;
  for (const auto& entry : fs::directory_iterator(kSpecs)) {
    if (entry.path().extension() != ".json") continue;
    if (nlohmann::json::parse(Slurp(entry.path())).contains("qsc")) specs.push_back(entry.path());
  }
  std::sort(specs.begin(), specs.end());
  return specs;
}

TEST(EndToEnd, EveryShippedSpecSynthesizesAndCertifies) {
  const std::vector<fs::path> specs = ShippedSpecs();
  ASSERT_GE(specs.size(), 8u);
  for (const fs::path& spec : specs) {
    SCOPED_TRACE(spec.filename().string());
    const fs::path out = TempDir(spec.stem().string());
    ASSERT_EQ(Execute("check " + spec.string()).status, 0);
    const CommandResult run = Execute("synth " + spec.string() + " -o " + out.string());
    const nlohmann::json report = nlohmann::json::parse(Slurp(out / "report.json"));
    for (const char* key : {"qsc_report", "spec", "status", "abstraction", "sets", "invariant", "basin",
                            "practical_stability", "certificate", "timing"})
      EXPECT_TRUE(report.contains(key)) << key;
    for (const char* key : {"cells", "inputs", "transitions", "out_pairs", "seconds"})
      EXPECT_TRUE(report["abstraction"].contains(key)) << key;
    EXPECT_TRUE(report["certificate"]["ok"].get<bool>()) << run.output;
    for (const char* file : {"controller.json", "controller.qsct", "controller.h", "report.json"})
      EXPECT_TRUE(fs::exists(out / file)) << file;
    const bool realizable = report["status"] == "realizable";
    EXPECT_EQ(run.status, realizable ? 0 : 10) << run.output;
    EXPECT_EQ(report["practical_stability"]["holds"].get<bool>(), realizable);
    // The written controller passes the separate certify command, in both table formats.
    for (const char* table : {"controller.json", "controller.qsct"}) {
      const CommandResult certify = Execute("certify " + spec.string() + " " + (out / table).string());
      EXPECT_EQ(certify.status, realizable ? 0 : 10) << certify.output;
    }
    // 10 000 closed-loop runs on the concrete system find no violation.
    const CommandResult simulate =
        Execute("simulate " + spec.string() + " " + (out / "controller.qsct").string() + " --trials 10000 -o " + out.string(),
                QSC_RUN_EXE);
    EXPECT_EQ(simulate.status, 0) << simulate.output;
    const nlohmann::json sim = nlohmann::json::parse(Slurp(out / "simulation.json"));
    EXPECT_EQ(sim["violations"], 0);
    EXPECT_LE(sim["max_steps_seen"].get<int>(), sim["certified_max_steps"].get<int>());
    for (const char* page : {"report.html", "simulation.html"})
      EXPECT_EQ(std::system(("xmllint --noout " + (out / page).string()).c_str()), 0) << page;
    fs::remove_all(out);
  }
}

// The controller files are written during the certificate and put in place with the reports:
// a run over earlier outputs replaces all five and leaves no temporary or set-aside file.
TEST(EndToEnd, SynthReplacesItsOutputsAndLeavesNothingElse) {
  const fs::path out = TempDir("replace");
  const std::string spec = (kSpecs / "canon_unstable.json").string();
  ASSERT_EQ(Execute("synth " + spec + " -o " + out.string() + " --no-certify").status, 0);
  const nlohmann::json uncertified = nlohmann::json::parse(Slurp(out / "report.json"));
  ASSERT_EQ(Execute("synth " + spec + " -o " + out.string()).status, 0);
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(out)) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"controller.h", "controller.json", "controller.qsct", "report.html",
                                             "report.json"}));
  const nlohmann::json report = nlohmann::json::parse(Slurp(out / "report.json"));
  EXPECT_FALSE(uncertified["certificate"]["checked"].get<bool>());
  EXPECT_TRUE(report["certificate"]["checked"].get<bool>());  // the new report, not the old one
  EXPECT_TRUE(report["certificate"]["ok"].get<bool>());
  fs::remove_all(out);
}

// A singular A has no successor patterns; stored explicitly, 4.19e9 pairs would need about
// 42 GB: refused up front with the reason (exit 65), nothing written.
TEST(EndToEnd, RefusesAnExplicitAbstractionThatCannotFit) {
  const fs::path dir = fs::temp_directory_path() / ("qsc_too_big_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "singular.json")
      << R"({"qsc": 1, "system": {"A": [[1, 1], [1, 1]], "B": [[1, 0], [0, 1]]},
            "input": {"uniform": {"step": [1, 1], "lower": [-127.5, -127.5], "upper": [127.5, 127.5]}},
            "output": {"step": [1, 1]},
            "sets": {"K": {"hypercube": 126.5}, "H": {"hypercube": 1.5}}})";
  ASSERT_LT(qsc::synth::PhysicalMemoryBytes(), 40ull << 30) << "the refusal needs a machine below 40 GiB";
  const CommandResult run = Execute("synth " + (dir / "singular.json").string() + " -o " + (dir / "out").string());
  EXPECT_EQ(run.status, 65) << run.output;
  EXPECT_NE(run.output.find("$.sets.K"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("stored explicitly (explicit lists: A is singular)"), std::string::npos) << run.output;
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

// The benchmark command: one row per spec with the abstraction's figures, outputs written per
// spec, a broken spec reported in its row and in the exit code (65).
TEST(EndToEnd, BenchPrintsARowPerSpecAndReportsBrokenOnes) {
  const fs::path out = fs::temp_directory_path() / ("qsc_bench_" + std::to_string(::getpid()));
  const CommandResult run = Execute("bench " + (kSpecs / "canon_unstable.json").string() + " " +
                                    (kSpecs / "broken" / "nan_text.json").string() + " -o " + out.string());
  EXPECT_EQ(run.status, 65) << run.output;
  EXPECT_NE(run.output.find("| problem | cells | inputs | transitions |"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("| canon_unstable | 289 | 25 | 7685 | 5688 | patterns |"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("nan_text.json | invalid spec: $.system.A"), std::string::npos) << run.output;
  EXPECT_TRUE(fs::exists(out / "canon_unstable" / "controller.json"));
  EXPECT_TRUE(fs::exists(out / "canon_unstable" / "report.json"));
  fs::remove_all(out);
}

TEST(EndToEnd, CanonicalExampleFigures) {
  const fs::path out = TempDir("canon");
  ASSERT_EQ(Execute("synth " + (kSpecs / "canon_unstable.json").string() + " -o " + out.string()).status, 0);
  const nlohmann::json r = nlohmann::json::parse(Slurp(out / "report.json"));
  EXPECT_EQ(r["abstraction"]["cells"], 289);
  EXPECT_EQ(r["abstraction"]["inputs"], 25);
  EXPECT_EQ(r["abstraction"]["transitions"], 7685);
  EXPECT_EQ(r["sets"]["H_cells"], 49);
  EXPECT_EQ(r["sets"]["J_cells"], 169);
  EXPECT_EQ(r["invariant"]["cells"], 49);
  EXPECT_EQ(r["basin"]["cells"], 265);
  const nlohmann::json c = nlohmann::json::parse(Slurp(out / "controller.json"));
  EXPECT_EQ(c["qsc_controller"], 1);
  EXPECT_EQ(c["cells"].size(), 265u);
  fs::remove_all(out);
}

TEST(EndToEnd, HandEditedControllerIsRejectedNamingTheCell) {
  const fs::path out = TempDir("edited");
  const std::string spec = (kSpecs / "canon_unstable.json").string();
  ASSERT_EQ(Execute("synth " + spec + " -o " + out.string()).status, 0);
  nlohmann::json c = nlohmann::json::parse(Slurp(out / "controller.json"));
  for (auto& entry : c["cells"])
    if (entry["cell"] == nlohmann::json::array({0, 0})) entry["input"] = 24;  // u = 6 from the origin
  std::ofstream(out / "edited.json") << c.dump();
  const CommandResult run = Execute("certify " + spec + " " + (out / "edited.json").string());
  EXPECT_EQ(run.status, 10);
  EXPECT_NE(run.output.find("cell [0, 0]"), std::string::npos) << run.output;
  fs::remove_all(out);
}

TEST(EndToEnd, SimulateCatchesAHandEditedTableAndRejectsBadInput) {
  const fs::path out = TempDir("simulate");
  const std::string spec = (kSpecs / "canon_unstable.json").string();
  ASSERT_EQ(Execute("synth " + spec + " -o " + out.string()).status, 0);
  nlohmann::json c = nlohmann::json::parse(Slurp(out / "controller.json"));
  for (auto& entry : c["cells"])
    if (entry["cell"] == nlohmann::json::array({0, 0})) entry["input"] = 24;
  std::ofstream(out / "edited.json") << c.dump();
  const CommandResult run = Execute("simulate " + spec + " " + (out / "edited.json").string() + " -o " + out.string(), QSC_RUN_EXE);
  EXPECT_EQ(run.status, 10) << run.output;
  const nlohmann::json sim = nlohmann::json::parse(Slurp(out / "simulation.json"));
  EXPECT_GT(sim["violations"].get<int>(), 0);
  EXPECT_FALSE(sim["first_violation"].is_null());
  EXPECT_EQ(Execute("simulate " + spec + " /nonexistent.qsct -o " + out.string(), QSC_RUN_EXE).status, 66);
  std::ofstream(out / "broken.qsct") << "QSCT garbage";
  EXPECT_EQ(Execute("simulate " + spec + " " + (out / "broken.qsct").string() + " -o " + out.string(), QSC_RUN_EXE).status, 65);
  EXPECT_EQ(Execute("simulate /nonexistent.json " + (out / "controller.json").string() + " -o " + out.string(), QSC_RUN_EXE).status, 66);
  EXPECT_EQ(Execute("simulate " + spec, QSC_RUN_EXE).status, 64);
  EXPECT_EQ(Execute("simulate " + spec + " " + (out / "controller.json").string() + " --trials 0 -o " + out.string(), QSC_RUN_EXE).status, 64);
  fs::remove_all(out);
}

// A double beside its exact text edited (input 0 -> 0.5): certify and simulate refuse the table.
TEST(EndToEnd, TablesWhoseDoublesDisagreeWithTheirExactTextExit65) {
  const fs::path out = TempDir("exact_fields");
  const std::string spec = (kSpecs / "canon_unstable.json").string();
  ASSERT_EQ(Execute("synth " + spec + " -o " + out.string()).status, 0);
  nlohmann::json c = nlohmann::json::parse(Slurp(out / "controller.json"));
  ASSERT_EQ(c["inputs_exact"][12][0], "0");
  c["inputs"][12][0] = 0.5;
  std::ofstream(out / "edited.json") << c.dump();
  const std::string table = (out / "edited.json").string();
  for (const auto& [program, command] :
       {std::pair<std::string, std::string>{QSC_SYNTH_EXE, "certify " + spec + " " + table},
        std::pair<std::string, std::string>{QSC_RUN_EXE, "simulate " + spec + " " + table + " -o " + (out / "sim").string()}}) {
    const CommandResult run = Execute(command, program);
    EXPECT_EQ(run.status, 65) << run.output;
    EXPECT_NE(run.output.find("$.inputs[12][0]: 0.5 is not the nearest double of its exact value 0"), std::string::npos)
        << run.output;
  }
  EXPECT_FALSE(fs::exists(out / "sim"));
  fs::remove_all(out);
}

// A table is simulated only on its own grid and alphabet; another spec name is only a warning.
// A table that does not cover J (expm_two_input: sound, J cells outside its basin): the runs
// from starts without an entry are skipped, and the summary line says how many of all.
TEST(EndToEnd, SimulateSaysHowManyStartsItSkipped) {
  const fs::path out = TempDir("simulate_skipped");
  const std::string spec = (kSpecs.parent_path() / "tests" / "data" / "expm_two_input.json").string();
  ASSERT_EQ(Execute("synth " + spec + " -o " + out.string()).status, 10);
  const CommandResult run =
      Execute("simulate " + spec + " " + (out / "controller.json").string() + " --trials 2000 -o " + (out / "sim").string(), QSC_RUN_EXE);
  EXPECT_EQ(run.status, 0) << run.output;
  const nlohmann::json sim = nlohmann::json::parse(Slurp(out / "sim" / "simulation.json"));
  const std::uint64_t skipped = sim["initial_states"]["skipped_outside_table"].get<std::uint64_t>();
  const std::uint64_t runs = sim["trials"].get<std::uint64_t>();
  ASSERT_GT(skipped, 0u);
  EXPECT_EQ(runs + skipped, 2000u);
  EXPECT_NE(run.output.find(std::to_string(runs) + " runs of "), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("(" + std::to_string(skipped) + " of 2000 initial states in J skipped: their cell has no entry)"),
            std::string::npos)
      << run.output;
  fs::remove_all(out);
}

TEST(EndToEnd, SimulateRefusesATableForAnotherGrid) {
  const fs::path out = TempDir("other_grid");
  ASSERT_EQ(Execute("synth " + (kSpecs / "canon_unstable.json").string() + " -o " + out.string()).status, 0);
  const std::string table = (out / "controller.qsct").string();
  const fs::path half = fs::path(QSC_SOURCE_DIR) / "tests" / "data" / "canon_unstable_half_offset.json";
  const CommandResult run = Execute("simulate " + half.string() + " " + table + " -o " + (out / "sim").string(), QSC_RUN_EXE);
  EXPECT_EQ(run.status, 65) << run.output;
  EXPECT_NE(run.output.find("grid.offset_exact[0] = 0 differs from the spec's $.output.offset[0] = 1/8"), std::string::npos)
      << run.output;
  EXPECT_FALSE(fs::exists(out / "sim"));
  nlohmann::json renamed = nlohmann::json::parse(Slurp(kSpecs / "canon_unstable.json"));
  renamed["name"] = "renamed";
  std::ofstream(out / "renamed.json") << renamed.dump();
  const CommandResult warned =
      Execute("simulate " + (out / "renamed.json").string() + " " + table + " --trials 100 -o " + (out / "sim").string(), QSC_RUN_EXE);
  EXPECT_EQ(warned.status, 0) << warned.output;
  EXPECT_NE(warned.output.find("warning: the table was made for spec \"canon_unstable\""), std::string::npos) << warned.output;
  fs::remove_all(out);
}

// P3-like artefacts on a small problem: canon_unstable scaled by 1e-3 is flagged in double
// precision; the exact replay reports them as artefacts and the run passes.
TEST(EndToEnd, SimulateReportsNumericalArtefactsApartFromViolations) {
  const fs::path out = TempDir("artefacts");
  const std::string spec = (fs::path(QSC_SOURCE_DIR) / "tests" / "data" / "canon_unstable_milli.json").string();
  ASSERT_EQ(Execute("synth " + spec + " -o " + out.string()).status, 0);
  const CommandResult run =
      Execute("simulate " + spec + " " + (out / "controller.json").string() + " --trials 10000 -o " + out.string(), QSC_RUN_EXE);
  EXPECT_EQ(run.status, 0) << run.output;
  const nlohmann::json sim = nlohmann::json::parse(Slurp(out / "simulation.json"));
  EXPECT_EQ(sim["violations"], 0);
  EXPECT_GT(sim["numerical_artefacts"].get<int>(), 0);
  EXPECT_NE(run.output.find(" 0 violations, " + std::to_string(sim["numerical_artefacts"].get<int>()) + " numerical artefacts"),
            std::string::npos)
      << run.output;
  EXPECT_NE(Slurp(out / "simulation.html").find("numerical artefacts"), std::string::npos);
  fs::remove_all(out);
}

TEST(EndToEnd, SimulateSmallFaults) {
  const fs::path out = TempDir("small_faults");
  const std::string spec = (kSpecs / "canon_unstable.json").string();
  ASSERT_EQ(Execute("synth " + spec + " -o " + out.string()).status, 0);
  nlohmann::json c = nlohmann::json::parse(Slurp(out / "controller.json"));
  c["cells"] = nlohmann::json::array();
  std::ofstream(out / "empty.json") << c.dump();
  const CommandResult empty = Execute("simulate " + spec + " " + (out / "empty.json").string() + " -o " + out.string(), QSC_RUN_EXE);
  EXPECT_EQ(empty.status, 10) << empty.output;
  EXPECT_NE(empty.output.find("no initial state of J has an entry in the table"), std::string::npos) << empty.output;
  const std::string table = (out / "controller.json").string();
  for (const char* option : {"--seed -1", "--steps -1"}) {
    const CommandResult negative = Execute("simulate " + spec + " " + table + " " + option + " -o " + out.string(), QSC_RUN_EXE);
    EXPECT_EQ(negative.status, 64) << option << ": " << negative.output;
  }
  const CommandResult long_runs =
      Execute("simulate " + spec + " " + table + " --trials 20 --steps 200000 -o " + out.string(), QSC_RUN_EXE);
  EXPECT_EQ(long_runs.status, 0) << long_runs.output;
  EXPECT_LT(fs::file_size(out / "simulation.html"), 1000000u);
  EXPECT_LT(fs::file_size(out / "simulation.json"), 100000u);
  EXPECT_EQ(std::system(("xmllint --noout " + (out / "simulation.html").string()).c_str()), 0);
  fs::remove_all(out);
}

// A memory controller.json (memory_scalar at memory 2, built from the independent reference and
// written by the runtime's writer) is run as a machine over windows; the tampered one (the start
// node of cell 0 sends the state out of K) is caught; a memory table for another grid is refused.
TEST(EndToEnd, SimulateRunsMemoryControllers) {
  const fs::path out = TempDir("memory");
  fs::create_directories(out);
  const std::string spec = (kSpecs / "memory_scalar.json").string();
  qsc::runtime::MemoryTable table = qsc::synth::testing::ReferenceMemoryTable(qsc::synth::ReadSpec(spec), 2);
  std::ofstream(out / "memory.json") << qsc::runtime::MemoryControllerJson(table);
  const CommandResult run =
      Execute("simulate " + spec + " " + (out / "memory.json").string() + " --trials 10000 -o " + (out / "sim").string(), QSC_RUN_EXE);
  EXPECT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("10000 runs of "), std::string::npos) << run.output;
  EXPECT_NE(run.output.find(" 0 violations, "), std::string::npos) << run.output;
  const nlohmann::json sim = nlohmann::json::parse(Slurp(out / "sim" / "simulation.json"));
  EXPECT_EQ(sim["memory"], 2);
  EXPECT_EQ(sim["trials"], 10000);
  EXPECT_EQ(sim["initial_states"]["skipped_outside_table"], 0);
  EXPECT_EQ(sim["violations"], 0);
  EXPECT_TRUE(sim["first_violation"].is_null());
  EXPECT_LE(sim["max_steps_seen"].get<int>(), sim["certified_max_steps"].get<int>());
  EXPECT_NE(Slurp(out / "sim" / "simulation.html").find("memory 2"), std::string::npos);
  EXPECT_EQ(std::system(("xmllint --noout " + (out / "sim" / "simulation.html").string()).c_str()), 0);

  table.nodes[table.Start(std::vector<std::int64_t>{0})].input = 12;  // u = 3 from cell 0
  std::ofstream(out / "tampered.json") << qsc::runtime::MemoryControllerJson(table);
  const CommandResult tampered =
      Execute("simulate " + spec + " " + (out / "tampered.json").string() + " --trials 10000 -o " + (out / "sim").string(), QSC_RUN_EXE);
  EXPECT_EQ(tampered.status, 10) << tampered.output;
  const nlohmann::json bad = nlohmann::json::parse(Slurp(out / "sim" / "simulation.json"));
  EXPECT_EQ(bad["memory"], 2);
  EXPECT_GT(bad["violations"].get<int>(), 0);
  EXPECT_EQ(bad["first_violation"]["step"], 1);
  EXPECT_NE(tampered.output.find("; first: run "), std::string::npos) << tampered.output;
  EXPECT_EQ(std::system(("xmllint --noout " + (out / "sim" / "simulation.html").string()).c_str()), 0);

  const CommandResult other = Execute("simulate " + (kSpecs / "scalar_unstable.json").string() + " " +
                                          (out / "memory.json").string() + " -o " + (out / "other").string(),
                                      QSC_RUN_EXE);
  EXPECT_EQ(other.status, 65) << other.output;
  EXPECT_NE(other.output.find("a table for another"), std::string::npos) << other.output;
  nlohmann::json broken = nlohmann::json::parse(Slurp(out / "memory.json"));
  broken["nodes"][0]["input"] = 99;
  std::ofstream(out / "broken.json") << broken.dump();
  const CommandResult refused =
      Execute("simulate " + spec + " " + (out / "broken.json").string() + " -o " + (out / "other").string(), QSC_RUN_EXE);
  EXPECT_EQ(refused.status, 65) << refused.output;
  EXPECT_NE(refused.output.find("$.nodes[0].input"), std::string::npos) << refused.output;
  fs::remove_all(out);
}

// The engine's memory controllers (every shipped memory spec) run 10 000 closed-loop trials from J
// without a violation.
TEST(EndToEnd, SimulateRunsTheEnginesMemoryControllers) {
  std::size_t memory_specs = 0;
  for (const fs::path& spec : ShippedSpecs()) {
    const unsigned memory = nlohmann::json::parse(Slurp(spec)).value("/synthesis/memory"_json_pointer, 1u);
    if (memory == 1) continue;
    ++memory_specs;
    SCOPED_TRACE(spec.filename().string());
    const fs::path out = TempDir("engine_memory_" + spec.stem().string());
    const CommandResult synth = Execute("synth " + spec.string() + " -o " + out.string());
    ASSERT_EQ(synth.status, 0) << synth.output;
    const CommandResult run = Execute(
        "simulate " + spec.string() + " " + (out / "controller.json").string() + " --trials 10000 -o " + out.string(), QSC_RUN_EXE);
    EXPECT_EQ(run.status, 0) << run.output;
    const nlohmann::json sim = nlohmann::json::parse(Slurp(out / "simulation.json"));
    EXPECT_EQ(sim["memory"], memory);
    EXPECT_EQ(sim["violations"], 0);
    EXPECT_EQ(sim["initial_states"]["skipped_outside_table"], 0);
    EXPECT_LE(sim["max_steps_seen"].get<int>(), sim["certified_max_steps"].get<int>());
    fs::remove_all(out);
  }
  EXPECT_GE(memory_specs, 3u);
}

TEST(EndToEnd, FrictionExperimentsWriteResultsAndRejectBadConfigs) {
  const fs::path out = TempDir("friction");
  const std::string config = (kSpecs / "rotor_testbed.json").string();
  const CommandResult run = Execute("friction --config " + config + " --experiment 1 -o " + out.string(), QSC_RUN_EXE);
  ASSERT_EQ(run.status, 0) << run.output;
  const nlohmann::json results = nlohmann::json::parse(Slurp(out / "results.json"));
  for (const char* controller : {"pd", "model_based", "proposed"})
    for (const char* key : {"rms_error_deg", "max_error_deg", "rms_torque"})
      EXPECT_TRUE(results["experiment_1"][controller].contains(key)) << controller << " " << key;
  EXPECT_EQ(results["experiment_1"]["model_based"]["paper"]["rms_error_deg"], 0.051);  // Table I
  EXPECT_EQ(results["experiment_1"]["pd"]["paper"]["rms_torque"], 33.77);
  EXPECT_TRUE(results["experiment_1"]["proposed"].contains("rms_mu_minus_f"));
  EXPECT_TRUE(fs::exists(out / "exp1_proposed.csv"));
  EXPECT_EQ(std::system(("xmllint --noout " + (out / "report.html").string()).c_str()), 0);
  std::ofstream(out / "bad.json") << R"({"qsc_testbed": 2, "plant": {"motor_inertia": -0.2}})";
  const CommandResult bad = Execute("friction --config " + (out / "bad.json").string() + " -o " + (out / "x").string(), QSC_RUN_EXE);
  EXPECT_EQ(bad.status, 65);
  EXPECT_NE(bad.output.find("$.plant.motor_inertia"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(out / "x"));
  std::ofstream(out / "zero.json") << R"({"qsc_testbed": 2, "loop": {"sample_rate": 0}})";
  EXPECT_EQ(Execute("friction --config " + (out / "zero.json").string() + " -o " + out.string(), QSC_RUN_EXE).status, 65);
  std::ofstream(out / "unknown.json") << R"({"qsc_testbed": 2, "gains": {"gain": 3}})";
  EXPECT_EQ(Execute("friction --config " + (out / "unknown.json").string() + " -o " + out.string(), QSC_RUN_EXE).status, 65);
  EXPECT_EQ(Execute("friction --config /nonexistent.json -o " + out.string(), QSC_RUN_EXE).status, 66);
  EXPECT_EQ(Execute("friction --experiment 7 -o " + out.string(), QSC_RUN_EXE).status, 64);
  fs::remove_all(out);
}

TEST(EndToEnd, BrokenSpecsExit65AndLeaveOutputsUntouched) {
  const fs::path broken = kSpecs / "broken";
  const nlohmann::json expected = nlohmann::json::parse(Slurp(broken / "expected.json"));
  std::set<std::string> listed;
  for (const auto& [file, _] : expected.items()) listed.insert(file);
  std::set<std::string> present;
  for (const auto& entry : fs::directory_iterator(broken))
    if (entry.path().filename() != "expected.json") present.insert(entry.path().filename().string());
  EXPECT_EQ(listed, present) << "every broken spec needs an expectation";

  const fs::path out = TempDir("broken");
  fs::create_directories(out);
  std::ofstream(out / "controller.json") << "previous";
  for (const auto& [file, want] : expected.items()) {
    SCOPED_TRACE(file);
    const CommandResult run = Execute("synth " + (broken / file).string() + " -o " + out.string());
    EXPECT_EQ(run.status, 65) << run.output;
    EXPECT_NE(run.output.find(want["path"].get<std::string>() + ":"), std::string::npos) << run.output;
    EXPECT_NE(run.output.find(want["message"].get<std::string>()), std::string::npos) << run.output;
    EXPECT_EQ(Execute("check " + (broken / file).string()).status, 65);
  }
  EXPECT_EQ(Slurp(out / "controller.json"), "previous");
  EXPECT_EQ(std::distance(fs::directory_iterator(out), fs::directory_iterator()), 1);
  fs::remove_all(out);
}

TEST(EndToEnd, UsageAndIoErrorsHaveTheirExitCodes) {
  EXPECT_EQ(Execute("").status, 64);
  EXPECT_EQ(Execute("frobnicate").status, 64);
  EXPECT_EQ(Execute("synth").status, 64);
  EXPECT_EQ(Execute("--help").status, 0);
  EXPECT_EQ(Execute("synth --help").status, 0);
  EXPECT_EQ(Execute("check /nonexistent/spec.json").status, 66);
  // Output below a regular file cannot be created.
  const fs::path file = TempDir("file");
  std::ofstream(file) << "x";
  EXPECT_EQ(Execute("synth " + (kSpecs / "canon_unstable.json").string() + " -o " + (file / "sub").string()).status,
            73);
  fs::remove(file);
}

// An output that cannot be written is found before any work: each command below would otherwise
// fail later, with another code (65, 64, 66), or print its table first.
TEST(EndToEnd, UnwritableOutputExits73BeforeAnyWork) {
  const fs::path dir = TempDir("unwritable");
  fs::create_directories(dir);
  const fs::path file = dir / "file";
  std::ofstream(file) << "x";
  std::ofstream(dir / "singular.json")  // valid, refused by the work: 4.2e9 pairs stored explicitly
      << R"({"qsc": 1, "system": {"A": [[1, 1], [1, 1]], "B": [[1, 0], [0, 1]]},
            "input": {"uniform": {"step": [1, 1], "lower": [-127.5, -127.5], "upper": [127.5, 127.5]}},
            "output": {"step": [1, 1]}, "sets": {"K": {"hypercube": 126.5}, "H": {"hypercube": 1.5}}})";
  const std::string singular = (dir / "singular.json").string();
  ASSERT_EQ(Execute("check " + singular).status, 0);
  const std::string canon = (kSpecs / "canon_unstable.json").string();
  for (const fs::path& out : {file, file / "sub"}) {
    SCOPED_TRACE(out.string());
    for (const std::string& args : {"synth " + singular, "synth " + canon, "sweep " + canon + " --h 0.5:9:0.5",
                                    "bench " + canon}) {
      const CommandResult run = Execute(args + " -o " + out.string());
      EXPECT_EQ(run.status, 73) << args << ": " << run.output;
      EXPECT_NE(run.output.find("qsc-synth: cannot "), std::string::npos) << run.output;
      EXPECT_EQ(run.output.find("| problem |"), std::string::npos) << run.output;
    }
    for (const std::string& args : {"simulate " + canon + " /nonexistent.qsct", std::string("friction --config /nonexistent.json")}) {
      const CommandResult run = Execute(args + " -o " + out.string(), QSC_RUN_EXE);
      EXPECT_EQ(run.status, 73) << args << ": " << run.output;
      EXPECT_NE(run.output.find("qsc-run: cannot "), std::string::npos) << run.output;
    }
  }
  EXPECT_EQ(Slurp(file), "x");
  fs::remove_all(dir);
}

// Reads `fd` until `text` appears or the writer closes it (or a generous bound passes: the bound
// only keeps a broken run from hanging the suite); what was read.
std::string ReadUntil(int fd, const std::string& text) {
  std::string read;
  std::array<char, 4096> buffer;
  while (read.find(text) == std::string::npos) {
    pollfd ready{fd, POLLIN, 0};
    if (::poll(&ready, 1, 120000) <= 0) break;
    const ssize_t n = ::read(fd, buffer.data(), buffer.size());
    if (n <= 0) break;
    read.append(buffer.data(), static_cast<std::size_t>(n));
  }
  return read;
}

// A second run into a directory another run holds (here this test process) says it waits, writes
// nothing meanwhile, and completes once the directory is free.
TEST(EndToEnd, ASecondRunIntoADirectoryWaitsForTheFirst) {
  const fs::path out = TempDir("lock");
  std::optional<qsc::runtime::OutputDirectoryLock> first;
  first.emplace(out, [](const std::string& message) { FAIL() << message; });
  const std::string command =
      std::string(QSC_SYNTH_EXE) + " synth " + (kSpecs / "canon_unstable.json").string() + " -o " + out.string() + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output = ReadUntil(fileno(pipe), "\n");
  EXPECT_EQ(output, "qsc-synth: waiting for another qsc run writing " + out.string() + "\n");
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(out)) names.push_back(entry.path().filename().string());
  EXPECT_EQ(names, std::vector<std::string>{qsc::runtime::OutputDirectoryLock::kLockName});
  first.reset();
  output += ReadUntil(fileno(pipe), "no such text");
  const int status = pclose(pipe);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << output;
  EXPECT_NE(output.find("realizable"), std::string::npos) << output;
  EXPECT_TRUE(fs::exists(out / "controller.json"));
  EXPECT_FALSE(fs::exists(out / qsc::runtime::OutputDirectoryLock::kLockName));
  fs::remove_all(out);
}

// The temporaries of an interrupted run (".name.tmp.pid", named by the atomic writer) go at the
// next run into the directory; the user's files stay.
TEST(EndToEnd, TheNextRunRemovesStaleTemporaries) {
  const fs::path out = TempDir("stale");
  fs::create_directories(out);
  for (const char* stale : {".controller.json.tmp.99999", ".controller.qsct.tmp.4", ".simulation.json.tmp.123"})
    std::ofstream(out / stale) << std::string(1000, 's');
  std::ofstream(out / "notes.txt") << "mine";
  std::ofstream(out / ".notes.tmp") << "mine too";
  ASSERT_EQ(Execute("synth " + (kSpecs / "canon_unstable.json").string() + " -o " + out.string()).status, 0);
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(out)) names.insert(entry.path().filename().string());
  EXPECT_EQ(names, (std::set<std::string>{".notes.tmp", "controller.h", "controller.json", "controller.qsct",
                                          "notes.txt", "report.html", "report.json"}));
  EXPECT_EQ(Slurp(out / "notes.txt"), "mine");
  EXPECT_EQ(Slurp(out / ".notes.tmp"), "mine too");
  fs::remove_all(out);
}

// Specs of one name get their own subdirectories (the row says where), a name is never a path
// out of DIR, and an invalid spec before a valid one still exits 65.
TEST(EndToEnd, BenchGivesEachSpecItsOwnDirectory) {
  const fs::path out = TempDir("bench_names");
  const fs::path specs = TempDir("bench_specs");
  fs::create_directories(specs);
  nlohmann::json canon = nlohmann::json::parse(Slurp(kSpecs / "canon_unstable.json"));
  std::ofstream(specs / "a.json") << canon.dump();
  std::ofstream(specs / "b.json") << canon.dump();
  canon["name"] = "../escape";
  std::ofstream(specs / "c.json") << canon.dump();
  const CommandResult run = Execute("bench " + (kSpecs / "broken" / "nan_text.json").string() + " " +
                                    (specs / "a.json").string() + " " + (specs / "b.json").string() + " " +
                                    (specs / "c.json").string() + " -o " + out.string());
  EXPECT_EQ(run.status, 65) << run.output;
  EXPECT_NE(run.output.find("nan_text.json | invalid spec: "), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("| canon_unstable | 289 |"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("| canon_unstable (outputs in canon_unstable-2/) | 289 |"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("| ../escape (outputs in _._escape/) | 289 |"), std::string::npos) << run.output;
  for (const char* sub : {"canon_unstable", "canon_unstable-2", "_._escape"})
    EXPECT_TRUE(fs::exists(out / sub / "controller.json")) << sub;
  EXPECT_EQ(std::distance(fs::directory_iterator(out), fs::directory_iterator()), 3);
  EXPECT_FALSE(fs::exists(out.parent_path() / "escape"));
  fs::remove_all(out);
  fs::remove_all(specs);
}

// --help shows each option's default, in both commands.
TEST(EndToEnd, HelpShowsTheDefaults) {
  const std::string synth = Execute("synth --help").output;
  for (const char* shown : {"--threads UINT=0", "}=maximal", "}=auto"}) EXPECT_NE(synth.find(shown), std::string::npos) << shown << "\n" << synth;
  EXPECT_NE(Execute("sweep --help").output.find("--threads UINT=0"), std::string::npos);
  EXPECT_NE(Execute("bench --help").output.find("}=auto"), std::string::npos);
  const std::string simulate = Execute("simulate --help", QSC_RUN_EXE).output;
  for (const char* option : {"--trials", "--steps", "--seed"})
    EXPECT_TRUE(std::regex_search(simulate, std::regex(std::string(option) + " [^\n]*=[0-9]+\\s"))) << option << "\n" << simulate;
  const std::string friction = Execute("friction --help", QSC_RUN_EXE).output;
  EXPECT_TRUE(std::regex_search(friction, std::regex("--experiment [^\n]*=0\\s"))) << friction;  // 0 = all
}

// A mistyped command is named, with the list of commands.
TEST(EndToEnd, UnknownCommandsAreNamed) {
  const CommandResult synth = Execute("foo");
  EXPECT_EQ(synth.status, 64);
  EXPECT_EQ(synth.output, "qsc-synth: unknown command \"foo\" (commands: check, synth, analyze, sweep, bench, certify)\n");
  const CommandResult run = Execute("simulat x y", QSC_RUN_EXE);
  EXPECT_EQ(run.status, 64);
  EXPECT_EQ(run.output, "qsc-run: unknown command \"simulat\" (commands: simulate, friction, cascade)\n");
}

const fs::path kTestData = fs::path(QSC_SOURCE_DIR) / "tests" / "data";

// docs/outputs.md: the abstraction takes --threads threads, at most one per 64 cells of K.
TEST(EndToEnd, AbstractionThreadsAreAtMostOnePer64Cells) {
  const fs::path out = TempDir("threads");
  for (const auto& [spec, cells] : {std::pair{"scalar_unstable.json", 17}, std::pair{"canon_unstable.json", 289}}) {
    const CommandResult run = Execute("synth " + (kSpecs / spec).string() + " --threads 16 -o " + out.string());
    ASSERT_EQ(run.status, 0) << run.output;
    const nlohmann::json report = nlohmann::json::parse(Slurp(out / "report.json"));
    ASSERT_EQ(report["sets"]["K_cells"], cells);
    EXPECT_EQ(report["abstraction"]["threads"], std::max(1, std::min(16, cells / 64))) << spec;
  }
  fs::remove_all(out);
}

// --version: the version and the build's options, exit 0, for both commands.
TEST(EndToEnd, VersionNamesTheReleaseAndTheBuild) {
  const CommandResult synth = Execute("--version");
  EXPECT_EQ(synth.status, 0) << synth.output;
  EXPECT_EQ(synth.output.rfind(std::string("qsc-synth ") + QSC_VERSION + " (build ", 0), 0u) << synth.output;
  EXPECT_NE(synth.output.find("MPI ranks: "), std::string::npos) << synth.output;
  EXPECT_NE(synth.output.find("GMP "), std::string::npos) << synth.output;
  const CommandResult run = Execute("--version", QSC_RUN_EXE);
  EXPECT_EQ(run.status, 0) << run.output;
  EXPECT_EQ(run.output.rfind(std::string("qsc-run ") + QSC_VERSION + " (build ", 0), 0u) << run.output;
}

// An unrealizable verdict says what to change: the first J cell without an entry also as the states
// it holds, output words when the memoryless basin misses J, a larger H or a finer grid when H
// holds no controlled-invariant set.
TEST(EndToEnd, UnrealizableVerdictsSayWhatToChange) {
  const fs::path out = TempDir("unrealizable");
  // expm_two_input: the first uncovered J cell is [-6, -6], the states [-0.325, -0.275)^2 (step 0.05).
  CommandResult run = Execute("synth " + (kTestData / "expm_two_input.json").string() + " -o " + out.string());
  EXPECT_EQ(run.status, 10);
  EXPECT_NE(run.output.find("(first [-6, -6]: states [-0.325, -0.275) x [-0.325, -0.275))"), std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("; output words may enlarge the basin: try --memory 2;"), std::string::npos) << run.output;
  // memory_scalar at memory 1: H = [-1, 1] holds one cell, [-1/2, 1/2), and under x+ = 2x + u the
  // image of a cell is 2 wide: no input keeps it in that cell.
  run = Execute("synth " + (kSpecs / "memory_scalar.json").string() + " --memory 1 -o " + out.string());
  EXPECT_EQ(run.status, 10);
  EXPECT_NE(run.output.find("(first [0]: states [-0.5, 0.5)); no controlled-invariant set in H: enlarge H, refine the "
                            "grid or try output words (--memory 2);"),
            std::string::npos)
      << run.output;
  fs::remove_all(out);
}

// certify checks a table at the table's memory: a memory-2 table of a spec without
// synthesis.memory, whose H holds no complete cell (an error at memory 1 only), is checked, not
// refused, and certify's verdict is synth's; a memoryless table against a spec of memory 2 is
// checked as memoryless. Either mismatch is said in a note.
TEST(EndToEnd, CertifyChecksATableAtItsOwnMemory) {
  const fs::path out = TempDir("table_memory");
  const std::string spec = (kTestData / "memory_h_without_a_cell.json").string();
  EXPECT_EQ(Execute("check " + spec).status, 65);  // at the spec's own memory 1
  const CommandResult run = Execute("synth " + spec + " --memory 2 -o " + out.string());
  ASSERT_EQ(run.status, 10) << run.output;  // J is not covered: the verdict certify must repeat
  ASSERT_NE(run.output.find("is certified"), std::string::npos) << run.output;
  for (const char* table : {"controller.json", "controller.qsct"}) {
    const CommandResult check = Execute("certify " + spec + " " + (out / table).string());
    EXPECT_EQ(check.status, 10) << check.output;
    EXPECT_NE(check.output.find("note: the table has memory 2 and the spec's synthesis.memory is 1: checked at the "
                                "table's memory 2"),
              std::string::npos)
        << check.output;
    EXPECT_NE(check.output.find("certificate ok: the table is sound on its 0 nodes"), std::string::npos) << check.output;
  }
  const std::string memoryless = (kSpecs / "memory_scalar.json").string();
  const CommandResult scalar = Execute("synth " + memoryless + " --memory 1 -o " + (out / "m1").string());
  ASSERT_EQ(scalar.status, 10) << scalar.output;  // memory_scalar needs memory 2
  const CommandResult check = Execute("certify " + memoryless + " " + (out / "m1" / "controller.json").string());
  EXPECT_EQ(check.status, 10) << check.output;
  EXPECT_NE(check.output.find("note: the table is memoryless and the spec's synthesis.memory is 2"), std::string::npos)
      << check.output;
  EXPECT_NE(check.output.find("certificate ok"), std::string::npos) << check.output;
  fs::remove_all(out);
}

// A and B pasted from expm (full-precision doubles, two inputs): the certificate decides at a
// denominator far beyond 64 bits. The issue's spec is unrealizable (J sticks out of the basin):
// synth hands out the certified table of its basin and says so, and certify on that table agrees
// with it instead of crying FAILED.
TEST(EndToEnd, FullPrecisionDataAreCertified) {
  const fs::path out = TempDir("expm");
  const std::string spec = (kTestData / "expm_two_input.json").string();
  const CommandResult run = Execute("synth " + spec + " -o " + out.string());
  EXPECT_EQ(run.status, 10) << run.output;
  const nlohmann::json report = nlohmann::json::parse(Slurp(out / "report.json"));
  EXPECT_TRUE(report["certificate"]["ok"].get<bool>()) << run.output;
  EXPECT_TRUE(report["certificate"]["decided"].get<bool>());
  EXPECT_EQ(report["certificate"]["arithmetic"], "gmp");
  const std::string missing = std::to_string(report["practical_stability"]["J_cells_outside_basin"].get<int>()) +
                              " of " + std::to_string(report["sets"]["J_cells"].get<int>()) + " J cells have no entry";
  EXPECT_EQ(run.output.rfind("unrealizable: " + missing, 0), 0u) << run.output;
  EXPECT_NE(run.output.find("is certified"), std::string::npos) << run.output;
  ASSERT_TRUE(fs::exists(out / "controller.json"));
  const CommandResult check = Execute("certify " + spec + " " + (out / "controller.json").string());
  EXPECT_EQ(check.status, 10) << check.output;
  EXPECT_EQ(check.output.find("FAILED"), std::string::npos) << check.output;
  EXPECT_NE(check.output.find("certificate ok: the table is sound"), std::string::npos) << check.output;
  EXPECT_NE(check.output.find("does not solve the spec: " + missing), std::string::npos) << check.output;

  const std::string realizable = (kTestData / "expm_disturbed_offset.json").string();
  const CommandResult solved = Execute("synth " + realizable + " -o " + (out / "w").string());
  EXPECT_EQ(solved.status, 0) << solved.output;
  EXPECT_EQ(Execute("certify " + realizable + " " + (out / "w" / "controller.json").string()).status, 0);
  fs::remove_all(out);
}

// What synth and certify say agrees with their exit codes: 0 only with a table covering J, 10 with
// the J cells that have no entry named, and the same verdict from certify on the written table.
TEST(EndToEnd, MessagesAgreeWithTheExitCode) {
  std::vector<fs::path> specs = ShippedSpecs();
  specs.push_back(kTestData / "expm_two_input.json");
  for (const fs::path& spec : specs)
    for (const char* method : {"maximal", "rounding"}) {
      SCOPED_TRACE(spec.filename().string() + " " + method);
      const fs::path out = TempDir("verdict");
      const CommandResult run = Execute("synth " + spec.string() + " --method " + method + " -o " + out.string());
      if (run.status == 65) continue;  // no rounding controller for this system
      ASSERT_TRUE(run.status == 0 || run.status == 10) << run.output;
      const bool solved = run.status == 0;
      EXPECT_EQ(run.output.rfind("realizable: ", 0) == 0, solved) << run.output;
      EXPECT_EQ(run.output.find("covers all") != std::string::npos, solved) << run.output;
      const bool realizable_but = run.output.rfind("realizable (every J cell is in the maximal basin), but ", 0) == 0;
      EXPECT_EQ(run.output.find(realizable_but ? "J cells without an entry" : "J cells have no entry") != std::string::npos,
                !solved)
          << run.output;
      if (realizable_but) EXPECT_EQ(run.output.find("have no entry"), std::string::npos) << "ungrammatical: " << run.output;
      EXPECT_EQ(run.output.find("after at most 1 steps"), std::string::npos) << run.output;
      EXPECT_EQ(run.output.find("FAILED"), std::string::npos) << run.output;
      const CommandResult check = Execute("certify " + spec.string() + " " + (out / "controller.json").string());
      EXPECT_EQ(check.status, run.status) << check.output;
      EXPECT_EQ(check.output.find("FAILED"), std::string::npos) << check.output;
      fs::remove_all(out);
    }
}

// J = K: a closed J touching K's upper faces meets the cells above them, so no table covers J;
// check and synth say so and give the bounds that fit (K's cells end at 17/8 = 8.5 cells of 1/4).
TEST(EndToEnd, JStickingOutOfKIsExplained) {
  const fs::path out = TempDir("j_is_k");
  fs::create_directories(out);
  nlohmann::json spec = nlohmann::json::parse(Slurp(kSpecs / "canon_unstable.json"));
  spec["sets"]["J"] = spec["sets"]["K"];
  std::ofstream(out / "spec.json") << spec.dump();
  const std::string bounds = "lower >= [-17/8, -17/8] and upper < [17/8, 17/8]";
  const CommandResult check = Execute("check " + (out / "spec.json").string());
  EXPECT_EQ(check.status, 0);
  EXPECT_NE(check.output.find("J's outer cells reach beyond K's cells"), std::string::npos) << check.output;
  EXPECT_NE(check.output.find(bounds), std::string::npos) << check.output;
  const CommandResult run = Execute("synth " + (out / "spec.json").string() + " -o " + (out / "o").string());
  EXPECT_EQ(run.status, 10);
  EXPECT_NE(run.output.find(bounds), std::string::npos) << run.output;
  const CommandResult fits = Execute("check " + (kSpecs / "canon_unstable.json").string());
  EXPECT_EQ(fits.output.find("J's outer cells"), std::string::npos) << fits.output;
  fs::remove_all(out);
}

// Memory 2 on the scalar example: no memoryless controller exists, the memory-2 one covers J.
// The counts are those of the independent reference's windows (80 windows, 878 transitions, 24
// safe and invariant, every window in the basin) merged by translation key.
TEST(EndToEnd, MemoryControllerOfTheScalarExample) {
  const fs::path out = TempDir("memory");
  const std::string spec = (kSpecs / "memory_scalar.json").string();
  const qsc::synth::testing::MemoryReference ref = qsc::synth::testing::ReferenceMemory(qsc::synth::ReadSpec(spec), 2);
  ASSERT_EQ(ref.nodes, 80u);
  const qsc::synth::testing::TranslateCounts merged = qsc::synth::testing::CountTranslates(qsc::synth::ReadSpec(spec), ref);
  EXPECT_TRUE(merged.consistent);
  const CommandResult run = Execute("synth " + spec + " -o " + out.string());
  EXPECT_EQ(run.status, 0) << run.output;
  const nlohmann::json report = nlohmann::json::parse(Slurp(out / "report.json"));
  EXPECT_EQ(report["memory"], 2);
  EXPECT_EQ(report["abstraction"]["nodes"], merged.nodes);
  EXPECT_EQ(report["abstraction"]["transitions"], merged.transitions);
  EXPECT_EQ(report["sets"]["safe_nodes"], merged.safe);
  EXPECT_EQ(report["invariant"]["nodes"], merged.invariant);
  EXPECT_EQ(report["basin"]["nodes"], merged.basin);
  EXPECT_EQ(merged.basin, merged.nodes);
  EXPECT_EQ(report["basin"]["memoryless_cells"], 0);
  EXPECT_TRUE(report["practical_stability"]["holds"].get<bool>());
  EXPECT_TRUE(report["certificate"]["ok"].get<bool>()) << run.output;
  EXPECT_EQ(Execute("certify " + spec + " " + (out / "controller.json").string()).status, 0);
  const nlohmann::json table = nlohmann::json::parse(Slurp(out / "controller.json"));
  EXPECT_EQ(table["memory"], 2);
  EXPECT_EQ(table["nodes"].size(), merged.basin);
  // The same machine in controller.qsct and controller.h; certify and simulate accept the .qsct.
  const qsc::runtime::MemoryTable binary = qsc::runtime::ParseMemoryControllerBinary(Slurp(out / "controller.qsct"));
  EXPECT_EQ(qsc::runtime::MemoryControllerJson(binary), Slurp(out / "controller.json"));
  const CommandResult certify = Execute("certify " + spec + " " + (out / "controller.qsct").string());
  EXPECT_EQ(certify.status, 0) << certify.output;
  EXPECT_NE(certify.output.find("certificate ok: the table is sound on its " + std::to_string(merged.basin) + " nodes"), std::string::npos) << certify.output;
  const CommandResult simulate = Execute(
      "simulate " + spec + " " + (out / "controller.qsct").string() + " --trials 1000 -o " + (out / "sim").string(), QSC_RUN_EXE);
  EXPECT_EQ(simulate.status, 0) << simulate.output;
  EXPECT_EQ(nlohmann::json::parse(Slurp(out / "sim" / "simulation.json"))["memory"], 2);
  const std::string header = Slurp(out / "controller.h");
  EXPECT_NE(header.find("#define QSC_MEMORY 2\n#define QSC_NODES " + std::to_string(merged.basin) + "\n"), std::string::npos);
  EXPECT_NE(header.find("static inline int qsc_step(qsc_state* s, const long long cell[])"), std::string::npos);
  const CommandResult memoryless = Execute("synth " + spec + " --memory 1 -o " + (out / "m1").string());
  EXPECT_EQ(memoryless.status, 10) << memoryless.output;
  EXPECT_EQ(Execute("synth " + spec + " --memory 2 --method rounding -o " + (out / "r").string()).status, 65);
  fs::remove_all(out);
}

// analyze on a sampled plant: decimals a person can read, the exact fractions with --exact. For
// dc_motor, A = [[1, a], [0, d]]: det(zI - A) = (z - 1)(z - d), so S = |d| + |1 + d| = 1 + 2d
// with d = 0.9048374180359595 (exactly its decimal text).
TEST(EndToEnd, AnalyzePrintsDecimalsFirst) {
  const std::string spec = (kSpecs / "sampled" / "dc_motor.json").string();
  const CommandResult run = Execute("analyze " + spec);
  EXPECT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("S = ||a||_1 ≈ 2.80967, |det A| ≈ 0.904837\n"), std::string::npos) << run.output;
  std::istringstream lines(run.output);
  for (std::string line; std::getline(lines, line);) EXPECT_LT(line.size(), 200u) << line;
  const CommandResult exact = Execute("analyze " + spec + " --exact");
  EXPECT_EQ(exact.status, 0) << exact.output;
  EXPECT_NE(exact.output.find("S = ||a||_1 ≈ 2.80967 (exactly 2809674836071919/1000000000000000)"), std::string::npos)
      << exact.output;
  // A number that is its decimal is printed as it is, with "=".
  const CommandResult canon = Execute("analyze " + (kSpecs / "canon_unstable.json").string());
  EXPECT_NE(canon.output.find("h* = (mu + Delta S)/2 = 0.875\n"), std::string::npos) << canon.output;
}

TEST(EndToEnd, AnalyzeRoundingAndSweep) {
  for (const fs::path& spec : ShippedSpecs()) {
    const CommandResult run = Execute("analyze " + spec.string());
    EXPECT_EQ(run.status, 0) << spec;
    EXPECT_NE(run.output.find("S = ||a||_1"), std::string::npos) << run.output;
  }
  const std::string canon = (kSpecs / "canon_unstable.json").string();
  const fs::path out = TempDir("rounding");
  ASSERT_EQ(Execute("synth " + canon + " --method rounding -o " + out.string()).status, 0);
  const nlohmann::json report = nlohmann::json::parse(Slurp(out / "report.json"));
  EXPECT_EQ(report["controller"]["method"], "rounding");
  EXPECT_EQ(report["theory"]["h_star"]["exact"], "7/8");
  EXPECT_EQ(Execute("certify " + canon + " " + (out / "controller.json").string()).status, 0);
  const CommandResult multi = Execute("synth " + (kSpecs / "two_input.json").string() + " --method rounding -o " +
                                      (out / "multi").string());
  EXPECT_EQ(multi.status, 65) << multi.output;
  EXPECT_FALSE(fs::exists(out / "multi"));

  const CommandResult sweep = Execute("sweep " + canon + " --h 0.5:1.5:0.125 -o " + out.string());
  EXPECT_EQ(sweep.status, 0) << sweep.output;
  EXPECT_NE(sweep.output.find("smallest controlled-invariant H_h: 7/8"), std::string::npos) << sweep.output;
  // The smallest realizable h is that of the first row whose basin holds J (judged by a synthesis
  // of the spec with that H, independently of the sweep).
  const nlohmann::json rows = nlohmann::json::parse(Slurp(out / "sweep.json"))["rows"];
  std::string first_realizable;
  for (const auto& row : rows) {
    const std::string h = row["h"]["exact"];
    const bool realizable = SynthWithH(canon, h, out, "--no-certify").status == 0;
    EXPECT_EQ(row["realizable"].get<bool>(), realizable) << "h = " << h;
    if (realizable && first_realizable.empty()) first_realizable = h;
  }
  ASSERT_FALSE(first_realizable.empty());
  EXPECT_NE(sweep.output.find("smallest realizable H_h (spec's J): " + first_realizable), std::string::npos) << sweep.output;
  EXPECT_EQ(std::system(("xmllint --noout " + (out / "sweep.svg").string()).c_str()), 0);
  EXPECT_EQ(nlohmann::json::parse(Slurp(out / "sweep.json"))["rows"].size(), 9u);
  EXPECT_EQ(Execute("sweep " + canon + " --h 1:0:1 -o " + out.string()).status, 64);
  EXPECT_EQ(Execute("sweep " + canon + " --h 0.5:9:0.5 -o " + out.string()).status, 64);
  fs::remove_all(out);
}

// sweep --memory 1,2 on memory_coarse_velocity: memory 1 realizes no H_h in range, memory 2
// first at h = 1; separate synth runs with H = [-h, h]² agree (h = 1 and 3/4 at memory 2, the
// largest h at memory 1). --memory 0 is a usage error.
TEST(EndToEnd, SweepOverMemories) {
  const fs::path out = TempDir("sweep_memory");
  const std::string spec = (kSpecs / "memory_coarse_velocity.json").string();
  const CommandResult sweep = Execute("sweep " + spec + " --h 0.5:1.5:0.25 --memory 1,2 -o " + out.string());
  ASSERT_EQ(sweep.status, 0) << sweep.output;
  EXPECT_NE(sweep.output.find("memory 2 (230 nodes): smallest realizable H_h (spec's J): 1\n"), std::string::npos)
      << sweep.output;
  const nlohmann::json memories = nlohmann::json::parse(Slurp(out / "sweep.json"))["memory"];
  ASSERT_EQ(memories.size(), 2u);
  EXPECT_EQ(memories[0]["memory"], 1);
  EXPECT_TRUE(memories[0]["smallest_realizable_h"].is_null());
  EXPECT_EQ(memories[1]["memory"], 2);
  EXPECT_EQ(memories[1]["smallest_realizable_h"]["exact"], "1");
  EXPECT_EQ(memories[1]["realizable"], nlohmann::json::parse("[false, false, true, true, true]"));
  EXPECT_EQ(std::system(("xmllint --noout " + (out / "sweep.svg").string()).c_str()), 0);
  auto synth = [&](const std::string& h, unsigned memory) {
    return SynthWithH(spec, nlohmann::json::parse(h), out, "--memory " + std::to_string(memory));
  };
  const CommandResult at_1 = synth("1", 2), below = synth("0.75", 2), memoryless = synth("1.5", 1);
  EXPECT_EQ(at_1.status, 0) << at_1.output;
  EXPECT_EQ(below.status, 10) << below.output;
  EXPECT_EQ(memoryless.status, 10) << memoryless.output;
  EXPECT_EQ(Execute("sweep " + spec + " --h 1:1.5:0.5 --memory 0 -o " + out.string()).status, 64);
  fs::remove_all(out);
}


// Starts qsc-synth with `args` (output discarded); its pid.
pid_t Spawn(const std::vector<std::string>& args) {
  const pid_t child = ::fork();
  if (child == 0) {
    std::vector<char*> argv{const_cast<char*>(QSC_SYNTH_EXE)};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    std::freopen("/dev/null", "w", stdout);
    ::execv(QSC_SYNTH_EXE, argv.data());
    ::_exit(127);
  }
  return child;
}

int WaitExit(pid_t child) {
  int status = 0;
  ::waitpid(child, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::vector<std::string> DirectoryNames(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// SIGINT and SIGTERM sent to a running P4 synthesis (10^8 cells) end it within a second with
// 130 / 143, its lock removed and the outputs of an earlier run untouched.
TEST(EndToEnd, SignalsStopAP4SynthesisAtOnce) {
  using Clock = std::chrono::steady_clock;
  for (const int signal : {SIGINT, SIGTERM}) {
    SCOPED_TRACE(signal);
    const fs::path out = TempDir("signal_" + std::to_string(signal));
    fs::create_directories(out);
    std::ofstream(out / "report.json") << "earlier run";
    const pid_t child = Spawn({"synth", (kSpecs / "bench" / "P4.json").string(), "-o", out.string()});
    const auto started = Clock::now();
    while (!fs::exists(out / qsc::runtime::OutputDirectoryLock::kLockName) && Clock::now() - started < std::chrono::seconds(20))
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    ASSERT_TRUE(fs::exists(out / qsc::runtime::OutputDirectoryLock::kLockName));
    std::this_thread::sleep_for(std::chrono::seconds(1));  // into the abstraction
    const auto sent = Clock::now();
    ::kill(child, signal);
    EXPECT_EQ(WaitExit(child), signal == SIGINT ? 130 : 143);
    EXPECT_LT(std::chrono::duration<double>(Clock::now() - sent).count(), 1.0);
    EXPECT_EQ(DirectoryNames(out), std::vector<std::string>{"report.json"});
    EXPECT_EQ(Slurp(out / "report.json"), "earlier run");
    fs::remove_all(out);
  }
}

// --timeout stops a P4 synthesis at its deadline (exit 124); the output directory it created is gone.
TEST(EndToEnd, TimeoutStopsAP4Synthesis) {
  const fs::path out = TempDir("timeout");
  const auto started = std::chrono::steady_clock::now();
  const pid_t child = Spawn({"synth", (kSpecs / "bench" / "P4.json").string(), "-o", (out / "inner").string(), "--timeout", "1.5"});
  EXPECT_EQ(WaitExit(child), 124);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  EXPECT_GE(seconds, 1.5);
  EXPECT_LT(seconds, 4.0);  // start-up and exit, on a loaded machine
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace

namespace {

// --max-memory: P4 (about 3.2 GiB) refused at once within 1 GiB, before the abstraction is
// built; P1 at memory 2 refused while its windows are enumerated; a bad size is a usage error.
TEST(EndToEnd, MaxMemoryRefusesBeyondTheBudget) {
  const fs::path out = TempDir("max_memory");
  CommandResult run = Execute("synth " + (kSpecs / "bench" / "P4.json").string() + " -o " + out.string() + " --max-memory 1G");
  EXPECT_EQ(run.status, 65) << run.output;
  EXPECT_NE(run.output.find("refused for its size: $.sets.K: the synthesis over K's 104060401 cells x 9 inputs needs about"),
            std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("more than the memory budget of 1 GiB (--max-memory)"), std::string::npos) << run.output;
  EXPECT_FALSE(fs::exists(out));
  run = Execute("synth " + (kSpecs / "bench" / "P1.json").string() + " --memory 2 -o " + out.string() + " --max-memory 512M");
  EXPECT_EQ(run.status, 65) << run.output;
  EXPECT_NE(run.output.find("$.synthesis.memory: memory 2: the synthesis over the "), std::string::npos) << run.output;
  EXPECT_FALSE(fs::exists(out));
  // A small spec within a small budget: the estimate's fixed part is the program's own size.
  run = Execute("synth " + (kSpecs / "scalar_unstable.json").string() + " -o " + out.string() + " --max-memory 14M");
  EXPECT_EQ(run.status, 0) << run.output;
  run = Execute("synth " + (kSpecs / "memory_scalar.json").string() + " -o " + out.string() + " --max-memory 14M");
  EXPECT_EQ(run.status, 0) << run.output;
  run = Execute("synth " + (kSpecs / "memory_scalar.json").string() + " -o " + out.string() + " --max-memory lots");
  EXPECT_EQ(run.status, 64) << run.output;
  fs::remove_all(out);
}

// At memory 2 on a sampled plant (nearly every node has a window class and a successor pattern of
// its own) the budget holds during the node search: the run is refused, resident no more than
// 10 % beyond --max-memory. (The sanitizers' shadow memory is not the program's: there only the
// refusal is checked.)
TEST(EndToEnd, MaxMemoryHoldsDuringTheNodeSearch) {
  const fs::path out = TempDir("max_memory_nodes");
  const pid_t child = Spawn({"synth", (kSpecs / "sampled" / "pendulum.json").string(), "--memory", "2", "-o", out.string(),
                             "--max-memory", "64M"});
  int status = 0;
  struct rusage usage {};
  ASSERT_EQ(::wait4(child, &status, 0, &usage), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 65);
  EXPECT_FALSE(fs::exists(out));
#if !defined(__SANITIZE_ADDRESS__)
  const double resident_mib = static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB
  EXPECT_LE(resident_mib, 1.1 * 64) << "peak resident " << resident_mib << " MiB";
#endif
}

}  // namespace

namespace {

// report.json without what measures the run: its timings and the thread count.
nlohmann::json DeterministicReport(const fs::path& file) {
  nlohmann::json report = nlohmann::json::parse(Slurp(file));
  report.erase("timing");
  report["abstraction"].erase("seconds");
  report["abstraction"].erase("threads");
  report["certificate"].erase("seconds");
  return report;
}

// The same spec gives byte-identical controller files and the same report (less its timings)
// with 1 and 2 threads and from run to run: memoryless with patterns and with explicit lists,
// and memory controllers.
TEST(EndToEnd, OutputsAreDeterministic) {
  const std::vector<std::pair<std::string, std::string>> runs = {
      {"bench/P1.json", ""}, {"two_input.json", "--storage explicit"}, {"canon3.json", ""},
      {"memory_coarse_velocity.json", ""}, {"memory_scalar.json", "--memory 3"}};
  for (const auto& [spec, extra] : runs) {
    SCOPED_TRACE(spec + " " + extra);
    std::vector<fs::path> outs;
    for (const char* threads : {"1", "2", "2"}) {
      outs.push_back(TempDir("determinism_" + std::to_string(outs.size())));
      const CommandResult run = Execute("synth " + (kSpecs / spec).string() + " " + extra + " --threads " + threads +
                                        " -o " + outs.back().string());
      ASSERT_EQ(run.status, 0) << run.output;
    }
    for (std::size_t k = 1; k < outs.size(); ++k) {
      for (const char* file : {"controller.json", "controller.qsct", "controller.h"})
        EXPECT_TRUE(Slurp(outs[0] / file) == Slurp(outs[k] / file)) << file << " differs in run " << k;
      EXPECT_EQ(DeterministicReport(outs[0] / "report.json"), DeterministicReport(outs[k] / "report.json")) << k;
    }
    for (const fs::path& out : outs) fs::remove_all(out);
  }
}

// The cascade example: its supervisor needs memory 2 (memory 1 has no velocity knowledge, so no
// H cell); with it, the short cascade holds the guarantee with the friction-identifying loop and
// breaks it with PD, and says so in cascade.json and the exit code.
TEST(EndToEnd, CascadeSupervisorNeedsMemoryTwoAndHoldsOnlyWithTheIdentifyingLoop) {
  const fs::path example = fs::path(QSC_SOURCE_DIR) / "examples" / "cascade_rotor";
  const fs::path out = TempDir("cascade");
  const std::string spec = (example / "supervisor.json").string();
  EXPECT_EQ(Execute("synth " + spec + " --memory 1 -o " + (out / "m1").string()).status, 10);
  const CommandResult synth = Execute("synth " + spec + " -o " + (out / "m2").string());
  ASSERT_EQ(synth.status, 0) << synth.output;
  const nlohmann::json report = nlohmann::json::parse(Slurp(out / "m2" / "report.json"));
  EXPECT_EQ(report["memory"], 2);
  EXPECT_EQ(report["controller"]["covers_J"], true);
  EXPECT_EQ(report["basin"]["start_cells_memoryless_too"], 0);
  fs::create_directories(out);
  std::ofstream(out / "short.json") << R"({"qsc_cascade": 1, "testbed": ")" << (example / "inner_loop.json").string()
                                    << R"(", "supervisor": ")" << spec
                                    << R"(", "inner_controllers": ["proposed", "pd"], "trials": {"random": 2, "seed": 5}})";
  const CommandResult run = Execute("cascade " + (out / "short.json").string() + " --controller " +
                                        (out / "m2" / "controller.qsct").string() + " -o " + (out / "run").string(),
                                    QSC_RUN_EXE);
  EXPECT_EQ(run.status, 10) << run.output;  // a guarantee broke
  EXPECT_NE(run.output.find("proposed: 6 trials, 0 violations: guarantee holds"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("guarantee broken"), std::string::npos) << run.output;
  const nlohmann::json cascade = nlohmann::json::parse(Slurp(out / "run" / "cascade.json"));
  EXPECT_EQ(cascade["inner_controllers"]["proposed"]["guarantee_holds"], true);
  EXPECT_EQ(cascade["inner_controllers"]["pd"]["guarantee_holds"], false);
  EXPECT_TRUE(cascade["inner_controllers"]["pd"].contains("first_violation"));
  EXPECT_EQ(std::system(("xmllint --noout " + (out / "run" / "cascade.html").string()).c_str()), 0);
  fs::remove_all(out);
}

}  // namespace
