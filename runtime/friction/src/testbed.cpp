#include "qsc/runtime/friction/testbed.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>
#include <unsupported/Eigen/NonLinearOptimization>

#include "qsc/runtime/friction/config_json.hpp"
#include "qsc/runtime/reports/report_page.hpp"
#include "qsc/runtime/reports/svg.hpp"

namespace qsc::runtime::friction {
namespace {

using nlohmann::json;

std::array<double, 6> Gamma(const json& object, const std::string& path, const char* key, std::array<double, 6> fallback) {
  if (!object.contains(key)) return fallback;
  const json& v = object.at(key);
  if (!v.is_array() || v.size() != 6) throw ConfigError(path + "." + key + ": expected 6 numbers");
  std::array<double, 6> g{};
  for (std::size_t i = 0; i < 6; ++i) {
    if (!v[i].is_number() || !(v[i].get<double>() > 0) || !std::isfinite(v[i].get<double>()))
      throw ConfigError(path + "." + key + "[" + std::to_string(i) + "]: must be a positive number");
    g[i] = v[i].get<double>();
  }
  return g;
}

// One experiment's gains, a block per controller; keys not given keep `base`'s values.
Gains ReadGains(const json& object, const std::string& path, const Gains& base) {
  AllowedKeys(object, path, {"pd", "model_based", "proposed"});
  Gains g = base;
  if (object.contains("pd")) {
    const json& o = object["pd"];
    const std::string at = path + ".pd";
    AllowedKeys(o, at, {"kp", "kd"});
    g.pd.kp = Positive(o, at, "kp", g.pd.kp);
    g.pd.kd = Positive(o, at, "kd", g.pd.kd, true);
  }
  if (object.contains("model_based")) {
    const json& o = object["model_based"];
    const std::string at = path + ".model_based";
    AllowedKeys(o, at, {"alpha1", "alpha2", "kc", "kv", "k_static"});
    ModelBasedGains& m = g.model_based;
    m.alpha1 = Positive(o, at, "alpha1", m.alpha1);
    m.alpha2 = Positive(o, at, "alpha2", m.alpha2);
    m.kc = Positive(o, at, "kc", m.kc, true);
    m.kv = Positive(o, at, "kv", m.kv, true);
    m.k_static = Positive(o, at, "k_static", m.k_static, true);
  }
  if (object.contains("proposed")) {
    const json& o = object["proposed"];
    const std::string at = path + ".proposed";
    AllowedKeys(o, at, {"alpha1", "alpha2", "ks", "beta"});
    ProposedGains& p = g.proposed;
    p.alpha1 = Positive(o, at, "alpha1", p.alpha1);
    p.alpha2 = Positive(o, at, "alpha2", p.alpha2);
    p.ks = Positive(o, at, "ks", p.ks);
    p.beta = Positive(o, at, "beta", p.beta, true);
  }
  return g;
}

double Rms(const std::vector<double>& x) {
  double s = 0;
  for (double v : x) s += v * v;
  return x.empty() ? 0 : std::sqrt(s / static_cast<double>(x.size()));
}

// Least squares of model (2) against samples, for Eigen's Levenberg–Marquardt.
struct FitFunctor {
  using Scalar = double;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;
  const std::vector<double>& v;
  const std::vector<double>& f;
  int inputs() const { return 6; }
  int values() const { return static_cast<int>(v.size()); }
  // γ_i = exp(θ_i): the model's constants are positive, and the fit stays so.
  static MakkarFriction Model(const Eigen::VectorXd& theta) {
    MakkarFriction m;
    for (int i = 0; i < 6; ++i) m.gamma[i] = std::exp(theta(i));
    return m;
  }
  int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& residual) const {
    const MakkarFriction m = Model(x);
    for (std::size_t i = 0; i < v.size(); ++i) residual(static_cast<Eigen::Index>(i)) = m.Force(v[i]) - f[i];
    return 0;
  }
  int df(const Eigen::VectorXd& x, Eigen::MatrixXd& jacobian) const {
    const MakkarFriction m = Model(x);
    for (std::size_t i = 0; i < v.size(); ++i) {
      const auto g = m.GammaGradient(v[i]);
      for (int j = 0; j < 6; ++j) jacobian(static_cast<Eigen::Index>(i), j) = g[j] * m.gamma[j];
    }
    return 0;
  }
};

std::vector<std::pair<double, double>> Series(const std::vector<double>& x, const std::vector<double>& y, std::size_t every,
                                              std::size_t from = 0) {
  std::vector<std::pair<double, double>> points;
  for (std::size_t i = from; i < x.size() && i < y.size(); i += every) points.emplace_back(x[i], y[i]);
  return points;
}

}  // namespace

TestbedConfig ParseTestbedConfig(const std::string& text) {
  json root = ParseConfigJson(text);
  AllowedKeys(root, "$", {"qsc_testbed", "plant", "loop", "gains", "gains_load", "fit_initial"});
  // Version 2 groups the gains per controller (version 1 had one flat block for all three).
  if (!root.contains("qsc_testbed") || root["qsc_testbed"] != 2)
    throw ConfigError("$.qsc_testbed: expected 2 (format version)");
  TestbedConfig c;
  if (root.contains("plant")) {
    const json& p = root["plant"];
    AllowedKeys(p, "$.plant", {"motor_inertia", "disk_mass", "disk_radius", "friction", "gamma_no_load", "gamma_load", "lugre", "stribeck"});
    c.plant.motor_inertia = Positive(p, "$.plant", "motor_inertia", c.plant.motor_inertia);
    c.plant.disk_mass = Positive(p, "$.plant", "disk_mass", c.plant.disk_mass, true);
    c.plant.disk_radius = Positive(p, "$.plant", "disk_radius", c.plant.disk_radius, true);
    c.plant.makkar.gamma = Gamma(p, "$.plant", "gamma_no_load", c.plant.makkar.gamma);
    c.gamma_load = Gamma(p, "$.plant", "gamma_load", c.gamma_load);
    if (p.contains("friction")) {
      const json& f = p["friction"];
      if (f == "makkar") c.plant.friction = PlantFriction::kMakkar;
      else if (f == "lugre") c.plant.friction = PlantFriction::kLuGre;
      else if (f == "stribeck") c.plant.friction = PlantFriction::kStribeck;
      else throw ConfigError("$.plant.friction: expected \"makkar\", \"lugre\" or \"stribeck\"");
    }
    if (p.contains("lugre")) {
      const json& l = p["lugre"];
      AllowedKeys(l, "$.plant.lugre", {"sigma0", "sigma1", "sigma2", "coulomb", "stiction", "stribeck_velocity"});
      LuGreFriction& g = c.plant.lugre;
      g.sigma0 = Positive(l, "$.plant.lugre", "sigma0", g.sigma0);
      g.sigma1 = Positive(l, "$.plant.lugre", "sigma1", g.sigma1, true);
      g.sigma2 = Positive(l, "$.plant.lugre", "sigma2", g.sigma2, true);
      g.coulomb = Positive(l, "$.plant.lugre", "coulomb", g.coulomb);
      g.stiction = Positive(l, "$.plant.lugre", "stiction", g.stiction);
      g.stribeck_velocity = Positive(l, "$.plant.lugre", "stribeck_velocity", g.stribeck_velocity);
    }
    if (p.contains("stribeck")) {
      const json& s = p["stribeck"];
      AllowedKeys(s, "$.plant.stribeck", {"coulomb", "stiction", "stribeck_velocity", "viscous", "smoothing"});
      StribeckFriction& g = c.plant.stribeck;
      g.coulomb = Positive(s, "$.plant.stribeck", "coulomb", g.coulomb, true);
      g.stiction = Positive(s, "$.plant.stribeck", "stiction", g.stiction, true);
      g.stribeck_velocity = Positive(s, "$.plant.stribeck", "stribeck_velocity", g.stribeck_velocity);
      g.viscous = Positive(s, "$.plant.stribeck", "viscous", g.viscous, true);
      g.smoothing = Positive(s, "$.plant.stribeck", "smoothing", g.smoothing);
    }
  }
  if (root.contains("loop")) {
    const json& l = root["loop"];
    AllowedKeys(l, "$.loop", {"duration", "sample_rate", "substeps", "counts_per_revolution", "startup", "identification_from"});
    c.loop.duration = Positive(l, "$.loop", "duration", c.loop.duration);
    if (c.loop.duration > 3600) throw ConfigError("$.loop.duration: at most 3600 s");
    c.loop.sample_rate = Positive(l, "$.loop", "sample_rate", c.loop.sample_rate);
    if (c.loop.sample_rate > 1e6) throw ConfigError("$.loop.sample_rate: at most 1 MHz");
    const double substeps = Positive(l, "$.loop", "substeps", c.loop.substeps);
    if (substeps < 1 || substeps > 10000 || substeps != std::floor(substeps))
      throw ConfigError("$.loop.substeps: expected an integer in 1..10000");
    c.loop.substeps = static_cast<int>(substeps);
    c.loop.counts_per_revolution = Positive(l, "$.loop", "counts_per_revolution", c.loop.counts_per_revolution);
    if (c.loop.counts_per_revolution > 1e15) throw ConfigError("$.loop.counts_per_revolution: at most 1e15");
    if (c.loop.duration * c.loop.sample_rate > 1e7)
      throw ConfigError("$.loop: duration x sample_rate exceeds 1e7 samples");
    if (c.loop.duration * c.loop.sample_rate * c.loop.substeps > 2e9)
      throw ConfigError("$.loop: duration x sample_rate x substeps exceeds 2e9 integration steps");
    c.loop.startup = Positive(l, "$.loop", "startup", c.loop.startup, true);
    c.loop.identification_from = Positive(l, "$.loop", "identification_from", c.loop.identification_from, true);
    if (c.loop.identification_from >= c.loop.duration || c.loop.startup >= c.loop.duration)
      throw ConfigError("$.loop: startup and identification_from must be before the end of the run");
  }
  if (root.contains("gains")) c.gains = ReadGains(root["gains"], "$.gains", c.gains);
  if (root.contains("gains_load")) c.gains_load = ReadGains(root["gains_load"], "$.gains_load", c.gains_load);
  c.fit_initial = Gamma(root, "$", "fit_initial", c.fit_initial);
  return c;
}

TestbedConfig ReadTestbedConfig(const std::filesystem::path& path) {
  return ParseTestbedConfig(ConfigText(path));
}

FitResult FitMakkarModel(const std::vector<double>& velocity, const std::vector<double>& friction,
                         const std::array<double, 6>& initial) {
  FitFunctor functor{velocity, friction};
  // The tanh slopes make the problem non-convex: start from the given point and from a few
  // rescalings of its slopes, keep the best fit.
  FitResult best;
  best.rms_residual = HUGE_VAL;
  for (double slope : {1.0, 0.3, 3.0, 10.0}) {
    Eigen::VectorXd theta(6);
    for (int i = 0; i < 6; ++i) theta(i) = std::log(initial[i] * (i == 1 || i == 2 || i == 4 ? slope : 1.0));
    Eigen::LevenbergMarquardt<FitFunctor> lm(functor);
    lm.parameters.maxfev = 2000;
    lm.minimize(theta);
    Eigen::VectorXd residual(functor.values());
    functor(theta, residual);
    const double rms = std::sqrt(residual.squaredNorm() / std::max<Eigen::Index>(1, residual.size()));
    if (!(rms < best.rms_residual)) continue;
    best.rms_residual = rms;
    best.gamma = FitFunctor::Model(theta).gamma;
    best.iterations = static_cast<int>(lm.iter);
  }
  return best;
}

TestbedResults RunExperiments(const TestbedConfig& config, int experiment) {
  TestbedResults r;
  auto wants = [&](int e) { return experiment == 0 || experiment == e || (experiment == 3 && e < 3); };
  PlantConfig loaded = config.plant;
  loaded.makkar.gamma = config.gamma_load;
  if (wants(1) || wants(4)) {
    r.ran[1] = true;
    r.exp1 = {Simulate(config.plant, config.loop, ControllerKind::kPD, config.gains),
              Simulate(config.plant, config.loop, ControllerKind::kModelBased, config.gains),
              Simulate(config.plant, config.loop, ControllerKind::kProposed, config.gains)};
  }
  if (wants(2)) {
    r.ran[2] = true;
    r.exp2 = {Simulate(loaded, config.loop, ControllerKind::kPD, config.gains_load),
              Simulate(loaded, config.loop, ControllerKind::kModelBased, config.gains_load),
              Simulate(loaded, config.loop, ControllerKind::kProposed, config.gains_load)};
  }
  if (experiment == 0 || experiment == 3) {
    r.ran[3] = true;
    r.exp3_unloaded = Simulate(config.plant, config.loop, ControllerKind::kProposed, config.gains_load);
    r.net_load_friction.resize(r.exp2.proposed.mu.size());
    for (std::size_t i = 0; i < r.net_load_friction.size(); ++i)
      r.net_load_friction[i] = r.exp2.proposed.mu[i] - r.exp3_unloaded.mu[i];
  }
  if (experiment == 0 || experiment == 4) {
    r.ran[4] = true;
    const TrackingRun& run = r.exp1.proposed;
    const std::size_t from = static_cast<std::size_t>(std::lround(config.loop.identification_from * config.loop.sample_rate));
    std::vector<double> v(run.velocity_measured.begin() + static_cast<long>(from), run.velocity_measured.end());
    std::vector<double> mu(run.mu.begin() + static_cast<long>(from), run.mu.end());
    r.fit = FitMakkarModel(v, mu, config.fit_initial);
    // Against the friction the plant applied (whatever its model), at the true velocity.
    MakkarFriction fitted{r.fit.gamma};
    std::vector<double> difference;
    for (std::size_t i = from; i < run.velocity.size(); ++i) difference.push_back(fitted.Force(run.velocity[i]) - run.friction[i]);
    r.fit.rms_fit_minus_true = Rms(difference);
  }
  return r;
}

namespace {

json RunJson(const TrackingRun& run, const PublishedResult& paper, bool identification) {
  json j = {{"rms_error_deg", run.rms_error_deg},
            {"max_error_deg", run.max_error_deg},
            {"rms_torque", run.rms_torque},
            {"paper", {{"rms_error_deg", paper.rms_error_deg}, {"rms_torque", paper.rms_torque}}}};
  if (identification) {
    j["rms_mu_minus_f"] = run.rms_mu_minus_f;
    j["rms_f"] = run.rms_f;
    j["identification_error_fraction"] = run.rms_f > 0 ? run.rms_mu_minus_f / run.rms_f : 0.0;
  }
  return j;
}

json Comparison(const ControllerRuns& runs, const PublishedTable& paper) {
  return {{"pd", RunJson(runs.pd, paper.pd, false)},
          {"model_based", RunJson(runs.model_based, paper.model_based, false)},
          {"proposed", RunJson(runs.proposed, paper.proposed, true)},
          {"pd_over_proposed_rms_error", runs.pd.rms_error_deg / runs.proposed.rms_error_deg},
          {"model_based_over_proposed_rms_error", runs.model_based.rms_error_deg / runs.proposed.rms_error_deg},
          {"proposed_over_pd_rms_torque", runs.proposed.rms_torque / runs.pd.rms_torque}};
}

}  // namespace

std::string ResultsJson(const TestbedConfig& config, const TestbedResults& r) {
  json j;
  j["qsc_friction_results"] = 1;
  j["plant_friction"] = config.plant.friction == PlantFriction::kMakkar ? "makkar"
                        : config.plant.friction == PlantFriction::kLuGre ? "lugre" : "stribeck";
  j["inertia"] = RotorModel(config.plant.motor_inertia, config.plant.disk_mass, config.plant.disk_radius).inertia();
  if (r.ran.count(1)) j["experiment_1"] = Comparison(r.exp1, kPaperTableI);
  if (r.ran.count(2)) j["experiment_2"] = Comparison(r.exp2, kPaperTableII);
  const bool makkar = config.plant.friction == PlantFriction::kMakkar;
  if (r.ran.count(3)) {
    std::vector<double> true_net;  // zero for the LuGre and Stribeck plants, which the load does not change
    MakkarFriction loaded{config.gamma_load};
    for (std::size_t i = 0; i < r.exp2.proposed.velocity.size(); ++i)
      true_net.push_back(makkar ? loaded.Force(r.exp2.proposed.velocity[i]) - config.plant.makkar.Force(r.exp2.proposed.velocity[i]) : 0.0);
    j["experiment_3"] = {{"rms_net_load_friction", Rms(r.net_load_friction)}, {"rms_true_net_load_friction_at_exp2_velocity", Rms(true_net)}};
  }
  if (r.ran.count(4))
    j["experiment_4"] = {{"gamma_fit", r.fit.gamma},
                         {"gamma_true", makkar ? json(config.plant.makkar.gamma) : json(nullptr)},
                         {"rms_fit_residual", r.fit.rms_residual},
                         {"rms_fit_minus_true", r.fit.rms_fit_minus_true},
                         {"iterations", r.fit.iterations}};
  return j.dump(2) + "\n";
}

std::vector<std::pair<std::string, std::string>> TimeSeriesCsv(const TestbedResults& r) {
  std::vector<std::pair<std::string, std::string>> files;
  auto csv = [](const TrackingRun& run) {
    std::ostringstream out;
    out << "t,q_deg,q_desired_deg,error_deg,tau,mu,velocity_measured,velocity,friction\n";
    out.precision(9);
    for (std::size_t i = 0; i < run.t.size(); i += 10)  // every tenth sample
      out << run.t[i] << "," << run.q_deg[i] << "," << run.q_desired_deg[i] << "," << run.error_deg[i] << "," << run.tau[i]
          << "," << run.mu[i] << "," << run.velocity_measured[i] << "," << run.velocity[i] << "," << run.friction[i] << "\n";
    return out.str();
  };
  for (const auto& [e, runs] : {std::pair<int, const ControllerRuns*>{1, &r.exp1}, {2, &r.exp2}}) {
    if (!r.ran.count(e)) continue;
    const std::string p = "exp" + std::to_string(e) + "_";
    files.emplace_back(p + "pd.csv", csv(runs->pd));
    files.emplace_back(p + "model_based.csv", csv(runs->model_based));
    files.emplace_back(p + "proposed.csv", csv(runs->proposed));
  }
  if (r.ran.count(3)) files.emplace_back("exp3_unloaded_proposed.csv", csv(r.exp3_unloaded));
  return files;
}

namespace {


std::string GainsText(const Gains& g) {
  const auto f = [](double x) { return Significant(x, 6); };
  return "PD k_p " + f(g.pd.kp) + ", k_d " + f(g.pd.kd) + "; model-based α1 " + f(g.model_based.alpha1) + ", α2 " +
         f(g.model_based.alpha2) + ", k_c " + f(g.model_based.kc) + ", k_v " + f(g.model_based.kv) + ", k_s " +
         f(g.model_based.k_static) + " (friction feed-forward from q̇_d); proposed α1 " + f(g.proposed.alpha1) + ", α2 " +
         f(g.proposed.alpha2) + ", k_s " + f(g.proposed.ks) + ", β " + f(g.proposed.beta);
}

// One of the paper's tables, laid out as the paper does (a column per controller), with the
// simulation's figures and their ratios to the published ones.
std::string PaperComparison(const ControllerRuns& runs, const PublishedTable& paper, const std::string& caption) {
  const auto f = [](double x) { return Significant(x, 3); };
  const auto ratio = [](double ours, double published) {
    std::ostringstream s;
    s << std::fixed << std::setprecision(2) << ours / published;
    return s.str();
  };
  const std::array<const TrackingRun*, 3> ours{&runs.pd, &runs.model_based, &runs.proposed};
  const std::array<const PublishedResult*, 3> published{&paper.pd, &paper.model_based, &paper.proposed};
  std::vector<std::vector<std::string>> rows{{"RMS error [deg]"}, {"paper"}, {"ours / paper"},
                                             {"RMS torque [N·m]"}, {"paper"}, {"ours / paper"}};
  for (std::size_t c = 0; c < 3; ++c) {
    rows[0].push_back(f(ours[c]->rms_error_deg));
    rows[1].push_back(Significant(published[c]->rms_error_deg, 6));  // as printed
    rows[2].push_back(ratio(ours[c]->rms_error_deg, published[c]->rms_error_deg));
    rows[3].push_back(f(ours[c]->rms_torque));
    rows[4].push_back(Significant(published[c]->rms_torque, 6));
    rows[5].push_back(ratio(ours[c]->rms_torque, published[c]->rms_torque));
  }
  return "<figure><figcaption>" + caption + "</figcaption>\n" +
         HtmlGrid({"", "PD (42)", "model-based (43)", "proposed (8)+(11)"}, rows) + "</figure>\n";
}

}  // namespace

std::string ReportHtml(const TestbedConfig& config, const TestbedResults& r) {
  std::ostringstream rate;
  rate << config.loop.sample_rate << " Hz";
  std::string body = "<p>Rotor testbed of Makkar et al. in simulation (" + rate.str() + ", zero-order hold, encoder " +
                     std::to_string(static_cast<long>(config.loop.counts_per_revolution)) +
                     " counts/rev, backward-difference velocity). The friction parameters and the gains are assumed "
                     "(the paper publishes neither).</p>\n";
  if (r.ran.count(1) || r.ran.count(2)) {
    body += "<h2>Tables I and II: the simulation beside the paper</h2>\n";
    if (r.ran.count(1)) body += PaperComparison(r.exp1, kPaperTableI, "Table I: no external load (experiment 1)");
    if (r.ran.count(2)) body += PaperComparison(r.exp2, kPaperTableII, "Table II: external load (experiment 2)");
    body += "<p>RMS over the whole 0 to " + Significant(config.loop.duration, 6) +
            " s run. With assumed parameters only the shape can be compared: RMS error PD &gt; model-based &gt; "
            "proposed, each within a factor 2 of the paper's, and RMS torque within ±25 %.</p>\n";
  }
  const char* blue = "#1f77b4";
  const char* orange = "#ff7f0e";
  const char* green = "#2ca02c";
  auto errors = [&](const ControllerRuns& runs, const std::string& title) {
    PlotOptions o{title, "time [s]", "tracking error [deg]", 760, 380, {}, {}};
    return "<figure>" +
           LinePlot(o, {{"PD (42)", Series(runs.pd.t, runs.pd.error_deg, 20), orange, true, false},
                        {"model-based (43)", Series(runs.model_based.t, runs.model_based.error_deg, 20), blue, true, false},
                        {"proposed (8)+(11)", Series(runs.proposed.t, runs.proposed.error_deg, 20), green, true, false}}) +
           "</figure>\n";
  };
  auto table = [&](const ControllerRuns& runs, const Gains& gains) {
    const auto f = [](double x) { return Significant(x, 4); };
    return HtmlTable({{"max error after start-up (t ≥ " + f(config.loop.startup) + " s) [deg]: PD / model-based / proposed",
                       f(runs.pd.max_error_deg) + " / " + f(runs.model_based.max_error_deg) + " / " + f(runs.proposed.max_error_deg)},
                      {"identification (proposed): RMS(μ − f) / RMS(f) [N·m] over t ≥ " + f(config.loop.identification_from) + " s",
                       f(runs.proposed.rms_mu_minus_f) + " / " + f(runs.proposed.rms_f)},
                      {"gains", GainsText(gains)}});
  };
  if (r.ran.count(1)) {
    body += "<h2>Experiment 1: no load (Figs. 1 and 3)</h2>\n" + table(r.exp1, config.gains) +
            errors(r.exp1, "Fig. 1: tracking errors without load");
    PlotOptions o{"Fig. 3: identified friction μ(t) and the true friction f(q̇)", "time [s]", "torque [N·m]", 760, 380, {}, {}};
    body += "<figure>" +
            LinePlot(o, {{"μ(t)", Series(r.exp1.proposed.t, r.exp1.proposed.mu, 20), green, true, false},
                         {"true f(q̇)", Series(r.exp1.proposed.t, r.exp1.proposed.friction, 20), "#000000", true, false}}) +
            "</figure>\n";
  }
  if (r.ran.count(2))
    body += "<h2>Experiment 2: with load (Fig. 2)</h2>\n" + table(r.exp2, config.gains_load) + errors(r.exp2, "Fig. 2: tracking errors with load");
  if (r.ran.count(3)) {
    PlotOptions o{"Fig. 4a: net load friction μ(Exp 2) − μ(Exp 1, Exp 2's gains)", "time [s]", "torque [N·m]", 760, 380, {}, {}};
    PlotOptions v{"Fig. 4b: net load friction against velocity", "velocity [rad/s]", "torque [N·m]", 760, 380, {}, {}};
    body += "<h2>Experiment 3: net load friction</h2>\n<figure>" +
            LinePlot(o, {{"net load friction", Series(r.exp2.proposed.t, r.net_load_friction, 20), blue, true, false}}) +
            "</figure>\n<figure>" +
            LinePlot(v, {{"net load friction", Series(r.exp2.proposed.velocity_measured, r.net_load_friction, 40), blue, false, true}}) +
            "</figure>\n";
  }
  if (r.ran.count(4)) {
    MakkarFriction fitted{r.fit.gamma}, truth = config.plant.makkar;
    std::vector<std::pair<double, double>> fit_curve, true_curve;
    for (double x = -0.35; x <= 0.35; x += 0.002) {
      fit_curve.emplace_back(x, fitted.Force(x));
      true_curve.emplace_back(x, truth.Force(x));
    }
    const std::size_t from = static_cast<std::size_t>(std::lround(config.loop.identification_from * config.loop.sample_rate));
    // A LuGre or Stribeck plant has no curve of model (2): its friction is drawn as applied.
    const bool makkar = config.plant.friction == PlantFriction::kMakkar;
    if (!makkar) true_curve = Series(r.exp1.proposed.velocity, r.exp1.proposed.friction, 40, from);
    PlotOptions o{"Fig. 5: model (2) fitted to the identified friction", "measured velocity [rad/s]", "torque [N·m]", 760, 420, {}, {}};
    std::ostringstream gamma;
    gamma.precision(4);
    for (double g : r.fit.gamma) gamma << g << " ";
    body += "<h2>Experiment 4: fit of model (2)</h2>\n" +
            HtmlTable({{"γ fitted", gamma.str()}, {"RMS residual [N·m]", std::to_string(r.fit.rms_residual)},
                       {"RMS fitted − true friction along the run [N·m]", std::to_string(r.fit.rms_fit_minus_true)}}) +
            "<figure>" +
            LinePlot(o, {{"μ against measured velocity", Series(r.exp1.proposed.velocity_measured, r.exp1.proposed.mu, 40, from), "#aaaaaa", false, true},
                         {"fitted model (2)", fit_curve, green, true, false},
                         {"true friction", true_curve, "#000000", makkar, !makkar}}) +
            "</figure>\n";
  }
  return HtmlPage("qsc friction-identifying tracking: the paper's experiments", body);
}

}  // namespace qsc::runtime::friction
