#include "qsc/runtime/cascade/cascade_report.hpp"

#include <nlohmann/json.hpp>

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

std::string CascadeHtml(const CascadeConfig&, const Supervisor&, const CascadeResult&) { return "<!doctype html><p>TODO</p>\n"; }

}  // namespace qsc::runtime::cascade
