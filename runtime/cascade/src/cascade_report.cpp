#include "qsc/runtime/cascade/cascade_report.hpp"

#include <nlohmann/json.hpp>

#include "qsc/runtime/reports/report_page.hpp"
#include "qsc/runtime/reports/svg.hpp"

namespace qsc::runtime::cascade {
namespace {

using nlohmann::json;

json Pair(const ModelState& x) { return json::array({x[0], x[1]}); }

json BoxJson(const BoxD& box) { return {{"lower", box.lower}, {"upper", box.upper}}; }

json TrialJson(const Trial& t) {
  json j = {{"start", Pair(t.start)}, {"certified_steps", t.certified_steps}, {"max_error_deg", t.max_error},
            {"max_error_rate_deg_s", t.max_error_rate}, {"max_w", Pair(t.max_w)}, {"periods_outside_w", t.periods_outside_w},
            {"max_disk_speed_in_h_deg_s", t.max_disk_speed_in_h}};
  if (t.time_into_h) j["time_into_h_s"] = *t.time_into_h;
  if (t.first_outside_w) j["first_outside_w_s"] = *t.first_outside_w;
  if (!t.violation.empty()) j["violation"] = {{"what", t.violation}, {"time_s", t.violation_time}, {"state", Pair(t.violation_state)}};
  return j;
}

}  // namespace

std::string ControllerName(friction::ControllerKind kind) {
  switch (kind) {
    case friction::ControllerKind::kProposed: return "proposed";
    case friction::ControllerKind::kPD: return "pd";
    case friction::ControllerKind::kModelBased: return "model_based";
  }
  return "?";
}

std::string CascadeJson(const CascadeConfig& config, const Supervisor& supervisor, const CascadeResult& result) {
  json inner = json::object();
  for (const InnerLoopResult& r : result.inner) {
    json j;
    j["trials"] = r.trials.size();
    j["violations"] = r.violations;
    j["guarantee_holds"] = r.guarantee_holds();
    double worst_e = 0, worst_rate = 0, worst_time = 0, mean_time = 0;
    ModelState worst_w{};
    std::uint64_t outside_w = 0, reached = 0;
    for (const Trial& t : r.trials) {
      worst_e = std::max(worst_e, t.max_error);
      worst_rate = std::max(worst_rate, t.max_error_rate);
      for (std::size_t i = 0; i < 2; ++i) worst_w[i] = std::max(worst_w[i], t.max_w[i]);
      if (t.periods_outside_w) ++outside_w;
      if (t.time_into_h) {
        ++reached;
        worst_time = std::max(worst_time, *t.time_into_h);
        mean_time += *t.time_into_h;
      }
    }
    j["worst_tracking_error_deg"] = worst_e;
    j["worst_tracking_error_rate_deg_s"] = worst_rate;
    j["worst_w"] = Pair(worst_w);
    j["trials_with_w_outside_W"] = outside_w;
    j["time_into_h_s"] = {{"max", worst_time}, {"mean", reached ? mean_time / static_cast<double>(reached) : 0.0}};
    if (r.first_violation) {
      const Trial& t = r.trials[*r.first_violation];
      j["first_violation"] = {{"trial", *r.first_violation}, {"what", t.violation}, {"time_s", t.violation_time},
                              {"state", Pair(t.violation_state)}, {"start", Pair(t.start)}};
    }
    json trials = json::array();
    for (const Trial& t : r.trials) trials.push_back(TrialJson(t));
    j["per_trial"] = std::move(trials);
    inner[ControllerName(r.kind)] = std::move(j);
  }
  const json doc = {
      {"qsc_cascade_result", 1},
      {"supervisor", {{"spec", supervisor.system.name}, {"memory", supervisor.table.memory}, {"nodes", supervisor.table.nodes.size()},
                      {"period_s", supervisor.generator.period}, {"leak", supervisor.generator.leak},
                      {"W", supervisor.system.W ? BoxJson(*supervisor.system.W) : json()}, {"K", BoxJson(supervisor.system.K)},
                      {"H", BoxJson(supervisor.system.H)}, {"J", BoxJson(supervisor.system.J)}}},
      {"load", config.load},
      {"trials", {{"corners", 4}, {"random", config.random_trials}, {"seed", config.seed}, {"run_in_s", config.run_in},
                  {"hold_s", config.hold}}},
      {"inner_controllers", inner}};
  return doc.dump(2) + "\n";
}

std::string DisturbanceJson(const CascadeConfig& config, const LinearSystem& system, const std::vector<Measurement>& measured) {
  json inner = json::object();
  for (const Measurement& m : measured)
    inner[ControllerName(m.kind)] = {{"sequences", m.sequences}, {"max_error_deg", m.max_error},
                                     {"max_error_rate_deg_s", m.max_error_rate}, {"max_w", Pair(m.max_w)},
{"suggested_W_half_widths", Pair(m.suggested)}};
  const json doc = {{"qsc_disturbance_measurement", 1},
                    {"spec", system.name},
                    {"spec_W", system.W ? BoxJson(*system.W) : json()},
                    {"load", config.load},
                    {"sequences", config.measurement.sequences},
                    {"duration_s", config.measurement.duration},
                    {"seed", config.measurement.seed},
                    {"margin", config.measurement.margin},
                    {"inner_controllers", inner}};
  return doc.dump(2) + "\n";
}

namespace {

// K, J and H take grey, olive and green; the trials the others.
const char* const kColours[] = {"#1f77b4", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#d62728", "#000000"};

std::string Colour(std::size_t i) { return kColours[i % (sizeof kColours / sizeof kColours[0])]; }

std::string Title(friction::ControllerKind kind) {
  switch (kind) {
    case friction::ControllerKind::kProposed: return "friction-identifying loop (8), (11)";
    case friction::ControllerKind::kPD: return "PD loop (42)";
    case friction::ControllerKind::kModelBased: return "model-based loop (43)";
  }
  return "?";
}

std::string StateText(const ModelState& x) { return "(" + Significant(x[0], 4) + " deg, " + Significant(x[1], 4) + " deg/s)"; }

std::string TrialLabel(const InnerLoopResult& r, std::size_t k) {
  const Trial& t = r.trials[r.traced[k]];
  std::string label = "trial " + std::to_string(r.traced[k]) + " from " + StateText(t.start);
  if (!t.violation.empty()) label += ": " + t.violation + " at " + Significant(t.violation_time, 3) + " s";
  return label;
}

PlotSeries Box(const BoxD& box, const std::string& label, const std::string& colour) {
  PlotSeries s;
  s.label = label;
  s.colour = colour;
  s.points = {{box.lower[0], box.lower[1]}, {box.upper[0], box.lower[1]}, {box.upper[0], box.upper[1]},
              {box.lower[0], box.upper[1]}, {box.lower[0], box.lower[1]}};
  s.markers = false;
  return s;
}

// The phase plane (q, v) of the traced trials with K, H and J.
std::string PhasePlane(const Supervisor& supervisor, const InnerLoopResult& r) {
  std::vector<PlotSeries> series = {Box(supervisor.system.K, "K", "#7f7f7f"), Box(supervisor.system.J, "J", "#bcbd22"),
                                    Box(supervisor.system.H, "H", "#2ca02c")};
  for (std::size_t k = 0; k < r.traces.size(); ++k) {
    PlotSeries s;
    s.label = TrialLabel(r, k);
    s.colour = Colour(k + 3);
    for (const ModelState& x : r.traces[k].x) s.points.emplace_back(x[0], x[1]);
    s.markers = true;
    series.push_back(std::move(s));
  }
  PlotOptions o;
  o.title = "Phase plane at the supervisor's instants: " + Title(r.kind);
  o.x_label = "position q [deg] (cells of " + Significant(supervisor.system.step[0], 3) + " deg)";
  o.y_label = "reference velocity v [deg/s] (not observed)";
  o.width = 760;
  o.height = 520 + 18 * static_cast<int>(r.traces.size());
  return LinePlot(o, series);
}

std::string Symbols(const InnerLoopResult& r) {
  std::vector<PlotSeries> series;
  for (std::size_t k = 0; k < r.traces.size(); ++k) {
    PlotSeries s;
    s.label = TrialLabel(r, k);
    s.colour = Colour(k + 3);
    const Trace& trace = r.traces[k];
    for (std::size_t j = 0; j < trace.acceleration.size(); ++j) {  // held over each period
      s.points.emplace_back(trace.t[j], trace.acceleration[j]);
      if (j + 1 < trace.t.size()) s.points.emplace_back(trace.t[j + 1], trace.acceleration[j]);
    }
    s.markers = false;
    series.push_back(std::move(s));
  }
  PlotOptions o;
  o.title = "Symbols sent: " + Title(r.kind);
  o.x_label = "time since the supervisor's start [s]";
  o.y_label = "acceleration level a [deg/s^2]";
  o.width = 760;
  o.height = 420 + 18 * static_cast<int>(r.traces.size());
  return LinePlot(o, series);
}

// w₁ of every period against the spec's W, and the tracking error e between the instants.
std::string DisturbancePlots(const Supervisor& supervisor, const InnerLoopResult& r) {
  std::vector<PlotSeries> w, e;
  for (std::size_t k = 0; k < r.traces.size(); ++k) {
    const Trace& trace = r.traces[k];
    PlotSeries sw;
    sw.label = TrialLabel(r, k);
    sw.colour = Colour(k + 3);
    PlotSeries se = sw;
    for (std::size_t j = 0; j < trace.w.size(); ++j) sw.points.emplace_back(trace.t[j + 1], trace.w[j][0]);
    for (std::size_t i = 0; i < trace.t_fine.size(); ++i) se.points.emplace_back(trace.t_fine[i], trace.error[i]);
    se.markers = false;
    w.push_back(std::move(sw));
    e.push_back(std::move(se));
  }
  PlotOptions ow, oe;
  ow.title = "Disturbance w1 = e(t+T) - e(t) of each period against W: " + Title(r.kind);
  oe.title = "Tracking error e = q - q_ref of the inner loop: " + Title(r.kind);
  ow.x_label = oe.x_label = "time since the supervisor's start [s]";
  ow.y_label = "w1 [deg]";
  oe.y_label = "e [deg]";
  if (supervisor.system.W) {
    for (const double bound : {supervisor.system.W->upper[0], supervisor.system.W->lower[0]}) {
      PlotMarker m;
      m.label = "W bound " + Significant(bound, 3) + " deg";
      m.value = bound;
      m.vertical = false;
      ow.markers.push_back(m);
    }
  }
  for (PlotOptions* o : {&ow, &oe}) {
    o->width = 760;
    o->height = 420 + 18 * static_cast<int>(r.traces.size() + o->markers.size());
  }
  return LinePlot(ow, w) + LinePlot(oe, e);
}

std::string Summary(const Supervisor& supervisor, const CascadeResult& result) {
  std::vector<std::vector<std::string>> rows;
  for (const InnerLoopResult& r : result.inner) {
    double worst_w = 0, worst_e = 0, worst_time = 0, worst_speed = 0;
    std::uint64_t outside = 0;
    for (const Trial& t : r.trials) {
      worst_w = std::max(worst_w, t.max_w[0]);
      worst_e = std::max(worst_e, t.max_error);
      worst_speed = std::max(worst_speed, t.max_disk_speed_in_h);
      if (t.time_into_h) worst_time = std::max(worst_time, *t.time_into_h);
      if (t.periods_outside_w) ++outside;
    }
    std::string first = "none";
    if (r.first_violation) {
      const Trial& t = r.trials[*r.first_violation];
      first = "trial " + std::to_string(*r.first_violation) + " (from " + StateText(t.start) + "), " +
              Significant(t.violation_time, 3) + " s: " + t.violation + " at " + StateText(t.violation_state);
    }
    rows.push_back({Title(r.kind), std::to_string(r.trials.size()), std::to_string(r.violations),
                    r.guarantee_holds() ? "holds" : "broken", Significant(worst_e, 3), Significant(worst_w, 3),
                    std::to_string(outside), Significant(worst_time, 3), Significant(worst_speed, 3), first});
  }
  return HtmlGrid({"inner loop", "trials", "violations", "guarantee", "worst |e| [deg]", "worst |w1| [deg] (W: " +
                   (supervisor.system.W ? Significant(supervisor.system.W->upper[0], 3) : std::string("0")) + ")",
                   "trials with w outside W", "latest time into H [s]", "fastest disk in H [deg/s]", "first violation"},
                  rows);
}

}  // namespace

std::string CascadeHtml(const CascadeConfig& config, const Supervisor& supervisor, const CascadeResult& result) {
  const LinearSystem& sys = supervisor.system;
  std::string alphabet;
  for (const std::vector<double>& u : sys.inputs) alphabet += (alphabet.empty() ? "" : ", ") + Significant(u[0], 6);
  const auto box = [](const BoxD& b) {
    return "[" + Significant(b.lower[0], 6) + ", " + Significant(b.upper[0], 6) + "] deg x [" + Significant(b.lower[1], 6) +
           ", " + Significant(b.upper[1], 6) + "] deg/s";
  };
  std::string body = "<p>Every T the supervisor reads the disk's position quantized to cells and sends one acceleration "
                     "level; the inner loop tracks the smooth reference those levels generate, starting every period at "
                     "the disk's measured position. The table's guarantee (stay in K, be in H from the start node's "
                     "certified steps on) holds while the disturbance w of every period lies in W. A violation is the disk "
                     "leaving K, a window the table has no node for (the observations contradict the model), or the disk "
                     "outside H after its certified steps.</p>\n";
  body += Summary(supervisor, result);
  body += "<h2>Setup</h2>\n" + HtmlTable({
      {"supervisor spec", sys.name},
      {"memory, nodes", std::to_string(supervisor.table.memory) + ", " + std::to_string(supervisor.table.nodes.size())},
      {"period T, velocity leak l", Significant(supervisor.generator.period, 6) + " s, " + Significant(supervisor.generator.leak, 6)},
      {"acceleration levels [deg/s^2]", alphabet},
      {"cells", Significant(sys.step[0], 6) + " deg in q; " + Significant(sys.step[1], 6) + " deg/s in v (v is not observed)"},
      {"K", box(sys.K)}, {"H", box(sys.H)}, {"J", box(sys.J)},
      {"W", sys.W ? box(*sys.W) : std::string("{0}")},
      {"plant", config.load ? "with load (experiment 2's friction and gains)" : "without load"},
      {"trials", "4 corners of J and " + std::to_string(config.random_trials) + " random states (seed " +
                 std::to_string(config.seed) + "); run-in " + Significant(config.run_in, 3) + " s from rest; " +
                 Significant(config.hold, 3) + " s held after the certified steps"}});
  for (const InnerLoopResult& r : result.inner) {
    body += "<h2>" + XmlEscape(Title(r.kind)) + ": guarantee " + (r.guarantee_holds() ? "holds" : "broken") + "</h2>\n";
    body += PhasePlane(supervisor, r) + Symbols(r) + DisturbancePlots(supervisor, r);
  }
  return HtmlPage("Cascade: a memory-" + std::to_string(supervisor.table.memory) + " supervisor (" + sys.name +
                      ") over the tracking loop", body);
}

}  // namespace qsc::runtime::cascade
