#include "qsc/runtime/reports/simulation_report.hpp"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "qsc/runtime/reports/report_page.hpp"
#include "qsc/runtime/reports/svg.hpp"

namespace qsc::runtime {
namespace {

std::string Json(const LinearSystem& system, const TableHeader& table, const SimulationResult& r) {
  nlohmann::ordered_json j;
  j["qsc_simulation"] = 1;
  j["spec"] = system.name;
  j["controller_spec"] = table.spec_name;
  j["memory"] = r.memory;
  j["trials"] = r.trials;
  j["steps_per_trial"] = r.steps;
  j["initial_states"] = {{"corners_of_J", r.from_corners},
                         {"on_lower_cell_faces", r.from_lower_faces},
                         {"random_in_J", r.from_random},
                         {"skipped_outside_table", r.skipped_outside_table}};
  j["violations"] = r.violations;
  j["numerical_artefacts"] = r.numerical_artefacts;
  j["exact_replay"] = {{"note", "every run flagged in double precision is replayed exactly; violations are the "
                                "confirmed ones, numerical artefacts the others"},
                       {"partial_replays", r.partial_replays},
                       {"max_bits_past_flagged_step", kReplayBits}};
  j["certified_max_steps"] = r.certified_max_steps;
  j["max_steps_seen"] = r.max_steps_seen;
  if (r.first_violation) {
    nlohmann::ordered_json states = nlohmann::ordered_json::array();
    for (const auto& x : r.first_violation->trajectory.states) states.push_back(x);
    j["first_violation"] = {{"trial", r.first_violation->trial},
                            {"step", r.first_violation->step},
                            {"what", r.first_violation->what},
                            {"trajectory_stride", r.trajectory_stride},
                            {"trajectory_steps", r.first_violation->trajectory.steps},
                            {"trajectory", states}};
  } else {
    j["first_violation"] = nullptr;
  }
  if (r.first_artefact) {
    j["first_artefact"] = {{"trial", r.first_artefact->trial},
                           {"step", r.first_artefact->step},
                           {"what_in_double", r.first_artefact->what},
                           {"exact_steps_without_violation", r.first_artefact->exact_steps}};
  } else {
    j["first_artefact"] = nullptr;
  }
  return j.dump(2) + "\n";
}

// `table` is drawn on the cell map (for a memory table: its start nodes).
std::string Html(const LinearSystem& system, const ControllerTable& table, const SimulationResult& r) {
  std::string body;
  body += r.trials == 0 ? "<p class=\"bad\">No initial state of J has an entry in the table: nothing was run.</p>\n"
          : r.violations == 0
              ? "<p class=\"ok\">No violation in " + std::to_string(r.trials) + " closed-loop runs.</p>\n"
              : "<p class=\"bad\">" + std::to_string(r.violations) + " of " + std::to_string(r.trials) +
                    " runs violate the certified behaviour (confirmed by an exact replay).</p>\n";
  if (r.numerical_artefacts > 0)
    body += "<p>" + std::to_string(r.numerical_artefacts) +
            " runs flagged in double precision are numerical artefacts: their exact replay (rational state, the "
            "same disturbances) does not violate.</p>\n";
  std::vector<std::pair<std::string, std::string>> rows = {
      {"spec", system.name},
      {"controller memory", r.memory == 1 ? std::string("1 (memoryless: cell → input)")
                                          : std::to_string(r.memory) + " (a machine over windows of up to " +
                                                std::to_string(r.memory) + " cells)"},
      {"trials (runs from cells of the table)", std::to_string(r.trials)},
      {"steps per run", std::to_string(r.steps)},
      {"initial states: corners of J / lower cell faces / random", std::to_string(r.from_corners) + " / " +
                                                                        std::to_string(r.from_lower_faces) + " / " +
                                                                        std::to_string(r.from_random)},
      {"initial states in J without a table entry", std::to_string(r.skipped_outside_table)},
      {"certified max steps", std::to_string(r.certified_max_steps)},
      {"largest steps seen", std::to_string(r.max_steps_seen)},
      {"violations (confirmed exactly)", std::to_string(r.violations)},
      {"numerical artefacts (flagged in double, not confirmed)", std::to_string(r.numerical_artefacts)}};
  if (r.first_violation)
    rows.emplace_back("first violation", "run " + std::to_string(r.first_violation->trial) + ", step " +
                                             std::to_string(r.first_violation->step) + ": " + r.first_violation->what);
  if (r.first_artefact)
    rows.emplace_back("first artefact", "run " + std::to_string(r.first_artefact->trial) + ", step " +
                                            std::to_string(r.first_artefact->step) + " in double: " + r.first_artefact->what +
                                            "; exact replay: no violation in " +
                                            std::to_string(r.first_artefact->exact_steps) + " steps");
  if (r.trajectory_stride > 1)
    rows.emplace_back("plotted trajectories", "every " + std::to_string(r.trajectory_stride) + "th step, and the last");
  body += HtmlTable(rows);
  std::vector<Trajectory> shown = r.trajectories;
  if (r.first_violation) shown.insert(shown.begin(), r.first_violation->trajectory);
  CellMapOptions map;
  map.title = system.n() > 2 ? "Trajectories projected on (x1, x2), cells of the slice through the origin"
                             : "Closed-loop trajectories over the controller's cells";
  if (r.memory > 1) map.title += " (memory " + std::to_string(r.memory) + ": the start nodes' inputs and steps)";
  body += "<figure>" + CellMapSvg(system, table, map, shown) + "</figure>\n";
  // max_i |x_i| / H half-width against time: below 1 means inside H.
  PlotOptions plot;
  plot.title = "Distance to H over time (max_i |x_i| / h_i; below 1 is inside H)";
  plot.x_label = "step";
  plot.y_label = "max_i |x_i| / h_i";
  plot.markers.push_back({"H boundary", 1.0, false, "#2e7d32"});
  if (r.certified_max_steps > 0) plot.markers.push_back({"certified max steps", static_cast<double>(r.certified_max_steps)});
  std::vector<PlotSeries> series;
  const char* colours[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2"};
  for (std::size_t k = 0; k < shown.size() && k < 6; ++k) {
    PlotSeries s{"run " + std::to_string(k), {}, colours[k], true, false};
    for (std::size_t t = 0; t < shown[k].states.size(); ++t) {
      double worst = 0;
      for (std::size_t i = 0; i < system.n(); ++i) {
        const double centre = (system.H.upper[i] + system.H.lower[i]) / 2;
        const double half = (system.H.upper[i] - system.H.lower[i]) / 2;
        worst = std::max(worst, std::abs(shown[k].states[t][i] - centre) / half);
      }
      s.points.emplace_back(static_cast<double>(shown[k].steps[t]), worst);
    }
    series.push_back(std::move(s));
  }
  body += "<figure>" + LinePlot(plot, series) + "</figure>\n";
  return HtmlPage("qsc closed-loop simulation: " + system.name, body);
}

// The start nodes (one-cell windows) of a memory table as a memoryless table, for the cell map.
ControllerTable StartNodes(const MemoryTable& table) {
  ControllerTable starts;
  static_cast<TableHeader&>(starts) = table;
  for (const MemoryNode& node : table.nodes)
    if (node.cells.size() == table.step.size()) starts.Add(node.cells, node.input, node.steps);
  starts.SortCells();
  return starts;
}

}  // namespace

std::string SimulationJson(const LinearSystem& system, const ControllerTable& table, const SimulationResult& r) {
  return Json(system, table, r);
}
std::string SimulationJson(const LinearSystem& system, const MemoryTable& table, const SimulationResult& r) {
  return Json(system, table, r);
}
std::string SimulationHtml(const LinearSystem& system, const ControllerTable& table, const SimulationResult& r) {
  return Html(system, table, r);
}
std::string SimulationHtml(const LinearSystem& system, const MemoryTable& table, const SimulationResult& r) {
  return Html(system, StartNodes(table), r);
}

}  // namespace qsc::runtime
