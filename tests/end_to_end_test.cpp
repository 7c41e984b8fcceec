// Runs the qsc-synth command on the shipped specs and on one broken spec per validation rule.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "qsc/synth/spec.hpp"
#include <set>
#include <sstream>

namespace {

namespace fs = std::filesystem;

struct CommandResult {
  int status;
  std::string output;  // stdout and stderr
};

CommandResult Execute(const std::string& args, const std::string& program = QSC_SYNTH_EXE) {
  const std::string command = program + " " + args + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  std::string output;
  std::array<char, 4096> buffer;
  while (std::size_t n = fread(buffer.data(), 1, buffer.size(), pipe)) output.append(buffer.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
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

const fs::path kSpecs = fs::path(QSC_SOURCE_DIR) / "specs";

std::vector<fs::path> ShippedSpecs() {
  std::vector<fs::path> specs;
  for (const auto& entry : fs::directory_iterator(kSpecs))
    if (entry.path().extension() == ".json" && nlohmann::json::parse(Slurp(entry.path())).contains("qsc"))
      specs.push_back(entry.path());  // problem specs, not the schema or the testbed config
  std::sort(specs.begin(), specs.end());
  return specs;
}

TEST(EndToEnd, EveryShippedSpecSynthesizesAndCertifies) {
  const std::vector<fs::path> specs = ShippedSpecs();
  ASSERT_GE(specs.size(), 5u);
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
        Execute("simulate " + spec.string() + " " + (out / "controller.qsct").string() + " --trials 10000 -o " +
                    out.string(),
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

TEST(EndToEnd, FrictionExperimentsWriteResultsAndRejectBadConfigs) {
  const fs::path out = TempDir("friction");
  const std::string config = (kSpecs / "rotor_testbed.json").string();
  const CommandResult run = Execute("friction --config " + config + " --experiment 1 -o " + out.string(), QSC_RUN_EXE);
  ASSERT_EQ(run.status, 0) << run.output;
  const nlohmann::json results = nlohmann::json::parse(Slurp(out / "results.json"));
  for (const char* controller : {"pd", "model_based", "proposed"})
    for (const char* key : {"rms_error_deg", "max_error_deg", "rms_torque"})
      EXPECT_TRUE(results["experiment_1"][controller].contains(key)) << controller << " " << key;
  EXPECT_TRUE(results["experiment_1"]["proposed"].contains("rms_mu_minus_f"));
  EXPECT_TRUE(fs::exists(out / "exp1_proposed.csv"));
  EXPECT_EQ(std::system(("xmllint --noout " + (out / "report.html").string()).c_str()), 0);
  std::ofstream(out / "bad.json") << R"({"qsc_testbed": 1, "plant": {"motor_inertia": -0.2}})";
  const CommandResult bad = Execute("friction --config " + (out / "bad.json").string() + " -o " + (out / "x").string(), QSC_RUN_EXE);
  EXPECT_EQ(bad.status, 65);
  EXPECT_NE(bad.output.find("$.plant.motor_inertia"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(out / "x"));
  std::ofstream(out / "zero.json") << R"({"qsc_testbed": 1, "loop": {"sample_rate": 0}})";
  EXPECT_EQ(Execute("friction --config " + (out / "zero.json").string() + " -o " + out.string(), QSC_RUN_EXE).status, 65);
  std::ofstream(out / "unknown.json") << R"({"qsc_testbed": 1, "gains": {"gain": 3}})";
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
  EXPECT_EQ(std::system(("xmllint --noout " + (out / "sweep.svg").string()).c_str()), 0);
  EXPECT_EQ(nlohmann::json::parse(Slurp(out / "sweep.json"))["rows"].size(), 9u);
  EXPECT_EQ(Execute("sweep " + canon + " --h 1:0:1 -o " + out.string()).status, 64);
  EXPECT_EQ(Execute("sweep " + canon + " --h 0.5:9:0.5 -o " + out.string()).status, 64);
  fs::remove_all(out);
}

}  // namespace
