#include "qsc/runtime/cascade/cascade_report.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

namespace qsc::runtime::cascade {
namespace {

namespace fs = std::filesystem;
using friction::ControllerKind;

const fs::path kExample = fs::path(QSC_SOURCE_DIR) / "examples" / "cascade_rotor";

std::size_t Count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(CascadeReport, JsonAndHtmlSayWhatTheRunFound) {
  const fs::path dir = fs::temp_directory_path() / ("qsc_cascade_report_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  ASSERT_EQ(std::system((std::string(QSC_SYNTH_EXE) + " synth " + (kExample / "supervisor.json").string() + " -o " +
                         dir.string() + " >/dev/null 2>&1").c_str()),
            0);
  CascadeConfig c = ReadCascadeConfig(kExample / "cascade.json");
  c.random_trials = 0;
  c.inner = {ControllerKind::kPD, ControllerKind::kModelBased};
  const Supervisor supervisor = LoadSupervisor(c.supervisor_spec, dir / "controller.qsct");
  const CascadeResult result = RunCascade(c, supervisor, 2);

  const nlohmann::json doc = nlohmann::json::parse(CascadeJson(c, supervisor, result));
  EXPECT_EQ(doc["supervisor"]["memory"], 2);
  EXPECT_EQ(doc["supervisor"]["W"]["upper"][0], supervisor.system.W->upper[0]);
  for (const InnerLoopResult& r : result.inner) {
    const nlohmann::json& j = doc["inner_controllers"][ControllerName(r.kind)];
    EXPECT_EQ(j["trials"], 4);
    EXPECT_EQ(j["guarantee_holds"], r.guarantee_holds());
    EXPECT_EQ(j["violations"], r.violations);
    ASSERT_EQ(j["per_trial"].size(), 4u);
    std::uint64_t violations = 0;
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_EQ(j["per_trial"][i]["start"][0], r.trials[i].start[0]);
      violations += j["per_trial"][i].contains("violation");
    }
    EXPECT_EQ(violations, r.violations);
    if (r.first_violation) {
      EXPECT_EQ(j["first_violation"]["trial"], *r.first_violation);
      EXPECT_EQ(j["first_violation"]["what"], r.trials[*r.first_violation].violation);
    } else {
      EXPECT_FALSE(j.contains("first_violation"));
    }
  }

  const std::string html = CascadeHtml(c, supervisor, result);
  const fs::path page = dir / "cascade.html";
  std::ofstream(page) << html;
  EXPECT_EQ(std::system(("xmllint --noout " + page.string()).c_str()), 0);
  EXPECT_EQ(Count(html, "Phase plane at the supervisor"), 2u);
  EXPECT_EQ(Count(html, "against W"), 2u);
  EXPECT_NE(html.find("guarantee broken"), std::string::npos);  // the PD loop's section
  fs::remove_all(dir);
}

TEST(CascadeReport, DisturbanceJsonSuggestsTheMarginTimesTheMeasuredW) {
  CascadeConfig c = ReadCascadeConfig(kExample / "cascade.json");
  c.measurement.sequences = 3;
  c.measurement.duration = 1;
  c.inner = {ControllerKind::kProposed};
  const LinearSystem system = ReadSystem(c.supervisor_spec);
  const std::vector<Measurement> m = MeasureDisturbance(c, system, 1);
  const nlohmann::json doc = nlohmann::json::parse(DisturbanceJson(c, system, m));
  const nlohmann::json& p = doc["inner_controllers"]["proposed"];
  EXPECT_EQ(p["sequences"], 3);
  const double measured = p["max_w"][0], suggested = p["suggested_W_half_widths"][0];
  EXPECT_GE(suggested, c.measurement.margin * measured);
  EXPECT_LE(suggested, c.measurement.margin * measured * 1.1);  // two significant digits, rounded up
}

}  // namespace
}  // namespace qsc::runtime::cascade
