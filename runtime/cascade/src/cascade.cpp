#include "qsc/runtime/cascade/cascade.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <thread>

#include "qsc/runtime/friction/config_json.hpp"
#include "qsc/runtime/cascade/symbol_reference.hpp"
#include "qsc/runtime/friction/plant.hpp"
#include "qsc/runtime/quantizer/quantizer.hpp"
#include "qsc/runtime/reports/report_page.hpp"
#include "qsc/runtime/simulation/closed_loop.hpp"

namespace qsc::runtime::cascade {
namespace {

using friction::ConfigError;
using friction::ControllerKind;
using nlohmann::json;

constexpr double kDegree = 180.0 / M_PI;

friction::PlantConfig PlantOf(const CascadeConfig& config) {
  friction::PlantConfig plant = config.testbed.plant;
  if (config.load) plant.makkar.gamma = config.testbed.gamma_load;
  return plant;
}

const friction::Gains& GainsOf(const CascadeConfig& config) {
  return config.load ? config.testbed.gains_load : config.testbed.gains;
}

// A uniform double in [0, 1) from 53 random bits: the same sequence on every platform.
double Unit(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1p-53; }

// What one run of the inner loop saw, at the supervisor's instants and in between.
struct RunStats {
  double max_error = 0, max_error_rate = 0;
  ModelState max_w{};
  std::uint32_t periods_outside_w = 0;
  std::optional<double> first_outside_w;
};

// The supervisor's side of a run: called at instant j (time t from the supervisor's start) with
// the model state and the disk's velocity; returns the next symbol, or nothing to end the run.
using Decide = std::function<std::optional<double>(std::uint32_t j, double t, const ModelState& x, double disk_velocity)>;

// One plant, inner controller and reference generator, reused across runs (one per thread).
class InnerLoop {
 public:
  InnerLoop(const CascadeConfig& config, const LinearSystem& system, const Generator& generator, ControllerKind kind)
      : config_(config),
        plant_config_(PlantOf(config)),
        plant_(plant_config_),
        model_(plant_config_.motor_inertia, plant_config_.disk_mass, plant_config_.disk_radius),
        reference_(generator.period, generator.leak, M_PI / 180.0),
        system_(system),
        generator_(generator),
        kind_(kind) {
    const double rate = config.testbed.loop.sample_rate;
    samples_per_period_ = std::lround(generator.period * rate);
    resolution_ = 2 * M_PI / config.testbed.loop.counts_per_revolution;
  }

  // Runs from rest through the run-in to `start`, then lets `decide` send symbols. Fills `trace`
  // when given.
  RunStats Run(const ModelState& start, const Decide& decide, Trace* trace) {
    const friction::LoopConfig& loop = config_.testbed.loop;
    const double period = 1.0 / loop.sample_rate;
    const long run_in_samples = std::lround(config_.run_in * loop.sample_rate);
    const double t0 = static_cast<double>(run_in_samples) * period;
    reference_.Start(t0, start[0], start[1], t0);
    controller_.Configure(kind_, GainsOf(config_), model_, reference_, period);
    Eigen::VectorXd q(1), q_ref(1), v_ref(1), a_ref(1);
    reference_.At(0, q_ref, v_ref, a_ref);
    friction::PlantState state{q_ref(0), 0, 0};
    RunStats stats;
    ModelState x_prev{};
    double a_prev = 0;
    for (long k = 0;; ++k) {
      const double t = static_cast<double>(k) * period;
      q(0) = std::round(state.q / resolution_) * resolution_;  // the inner loop's fine encoder
      if (k >= run_in_samples && (k - run_in_samples) % samples_per_period_ == 0) {
        const auto j = static_cast<std::uint32_t>((k - run_in_samples) / samples_per_period_);
        const ModelState x{state.q * kDegree, reference_.velocity()};
        const double ts = t - t0;
        if (j > 0) Disturbance(x, x_prev, a_prev, ts, stats, trace);
        const std::optional<double> a = decide(j, ts, x, state.v * kDegree);
        if (trace) {
          trace->t.push_back(ts);
          trace->x.push_back(x);
          trace->disk_velocity.push_back(state.v * kDegree);
          if (a) trace->acceleration.push_back(*a);
        }
        if (!a) break;
        reference_.Send(*a, q(0) * kDegree);
        x_prev = x;
        a_prev = *a;
      }
      const double tau = controller_.Update(t, q)(0);
      if (k >= run_in_samples) {
        reference_.At(t, q_ref, v_ref, a_ref);
        const double e = (state.q - q_ref(0)) * kDegree, e_rate = (state.v - v_ref(0)) * kDegree;
        stats.max_error = std::max(stats.max_error, std::abs(e));
        stats.max_error_rate = std::max(stats.max_error_rate, std::abs(e_rate));
        if (trace && (k - run_in_samples) % 10 == 0) {
          trace->t_fine.push_back(t - t0);
          trace->error.push_back(e);
        }
      }
      plant_.Advance(state, tau, t, period, loop.substeps);
    }
    return stats;
  }

 private:
  // w = x − A x_prev − B a_prev against the spec's W.
  void Disturbance(const ModelState& x, const ModelState& x_prev, double a_prev, double t, RunStats& stats, Trace* trace) const {
    ModelState w{};
    bool outside = false;
    for (std::size_t i = 0; i < 2; ++i) {
      w[i] = x[i] - system_.A[i][0] * x_prev[0] - system_.A[i][1] * x_prev[1] - system_.B[i][0] * a_prev;
      stats.max_w[i] = std::max(stats.max_w[i], std::abs(w[i]));
      if (system_.W ? w[i] < system_.W->lower[i] || w[i] > system_.W->upper[i] : w[i] != 0) outside = true;
    }
    if (outside) {
      ++stats.periods_outside_w;
      if (!stats.first_outside_w) stats.first_outside_w = t;
    }
    if (trace) trace->w.push_back(w);
  }

  const CascadeConfig& config_;
  friction::PlantConfig plant_config_;
  friction::RotorPlant plant_;
  friction::RotorModel model_;
  SymbolReference reference_;
  friction::TrackingController controller_;
  const LinearSystem& system_;
  Generator generator_;
  ControllerKind kind_;
  long samples_per_period_ = 50;
  double resolution_ = 0;
};

// The supervisor of one trial: the table's finite-state machine on the quantized position,
// checked against K, and against H from the start node's certified steps on.
Trial SuperviseTrial(InnerLoop& loop, const Supervisor& supervisor, const ModelState& start, double hold, Trace* trace) {
  const LinearSystem& system = supervisor.system;
  const Quantizer quantizer = Quantizer::FromTable(supervisor.table);
  const auto hold_periods = static_cast<std::uint32_t>(std::ceil(hold / supervisor.generator.period - 1e-9));
  Trial trial;
  trial.start = start;
  std::uint32_t node = MemoryTable::kNone, horizon = 0;
  std::optional<std::uint32_t> last_outside_h;
  const auto violate = [&](const char* what, double t, const ModelState& x) {
    trial.violation = what;
    trial.violation_time = t;
    trial.violation_state = x;
    return std::nullopt;
  };
  const Decide decide = [&](std::uint32_t j, double t, const ModelState& x, double disk_velocity) -> std::optional<double> {
    const std::vector<double> state(x.begin(), x.end());
    if (!system.K.Contains(state)) return violate("left K", t, x);
    const bool in_h = system.H.Contains(state);
    if (!in_h) last_outside_h = j;
    if (j > 0 && j >= trial.certified_steps) {
      if (!in_h) return violate("outside H after its steps bound", t, x);
      trial.max_disk_speed_in_h = std::max(trial.max_disk_speed_in_h, std::abs(disk_velocity));
    }
    const std::vector<std::int64_t> cell = quantizer.Cell(state);
    node = j == 0 ? supervisor.table.Start(cell) : supervisor.table.Next(node, cell);
    if (node == MemoryTable::kNone) return violate("window outside the table", t, x);
    if (j == 0) {
      trial.certified_steps = supervisor.table.nodes[node].steps.value_or(0);
      horizon = trial.certified_steps + hold_periods;
    }
    if (j == horizon) return std::nullopt;
    const std::int32_t input = supervisor.table.nodes[node].input;
    return input < 0 ? 0.0 : system.inputs[static_cast<std::size_t>(input)][0];
  };
  const RunStats stats = loop.Run(start, decide, trace);
  trial.max_error = stats.max_error;
  trial.max_error_rate = stats.max_error_rate;
  trial.max_w = stats.max_w;
  trial.periods_outside_w = stats.periods_outside_w;
  trial.first_outside_w = stats.first_outside_w;
  if (trial.violation.empty())
    trial.time_into_h = (last_outside_h ? *last_outside_h + 1 : 0) * supervisor.generator.period;
  return trial;
}

// Runs `count` jobs on `threads` threads, job i on thread i mod threads.
void Parallel(std::size_t count, unsigned threads, const std::function<void(unsigned thread, std::size_t job)>& job) {
  threads = std::max(1u, std::min<unsigned>(threads, static_cast<unsigned>(std::max<std::size_t>(count, 1))));
  std::vector<std::thread> pool;
  for (unsigned w = 0; w < threads; ++w)
    pool.emplace_back([&, w] {
      for (std::size_t i = w; i < count; i += threads) job(w, i);
    });
  for (std::thread& t : pool) t.join();
}

std::vector<ModelState> Starts(const BoxD& J, std::uint32_t random, std::uint64_t seed) {
  std::vector<ModelState> starts;
  for (int corner = 0; corner < 4; ++corner)
    starts.push_back({corner & 1 ? J.upper[0] : J.lower[0], corner & 2 ? J.upper[1] : J.lower[1]});
  std::mt19937_64 rng(seed);
  for (std::uint32_t i = 0; i < random; ++i) {
    const double u = Unit(rng), v = Unit(rng);
    starts.push_back({J.lower[0] + u * (J.upper[0] - J.lower[0]), J.lower[1] + v * (J.upper[1] - J.lower[1])});
  }
  return starts;
}

double RoundUp(double x, int digits) {
  if (x <= 0) return 0;
  const double scale = std::pow(10.0, digits - 1 - std::floor(std::log10(x)));
  return std::ceil(x * scale - 1e-9) / scale;
}

ControllerKind ParseKind(const json& v, const std::string& path) {
  if (v == "proposed") return ControllerKind::kProposed;
  if (v == "pd") return ControllerKind::kPD;
  if (v == "model_based") return ControllerKind::kModelBased;
  throw ConfigError(path + ": expected \"proposed\", \"pd\" or \"model_based\"");
}

std::uint64_t Count(const json& object, const std::string& path, const char* key, std::uint64_t fallback, std::uint64_t max) {
  const double x = friction::Positive(object, path, key, static_cast<double>(fallback), true);
  if (x != std::floor(x) || x > static_cast<double>(max))
    throw ConfigError(path + "." + key + ": expected an integer in 0.." + std::to_string(max));
  return static_cast<std::uint64_t>(x);
}

}  // namespace

Generator GeneratorOf(const ExactSystem& s) {
  if (s.A.size() != 2 || s.B.size() != 2 || s.B[0].size() != 1)
    throw SystemError("$.system: the cascade's model has the state (q, q') and one input, the acceleration level");
  const Rational& leak = s.A[1][1];
  const Rational& period = s.B[1][0];
  if (s.A[0][0] != 1 || s.A[1][0] != 0 || leak < 0 || leak >= 1)
    throw SystemError("$.system.A: expected [[1, T(1+l)/2], [0, l]] with 0 <= l < 1 (the reference generator)");
  if (period <= 0 || period > 10) throw SystemError("$.system.B: expected [[T^2/2], [T]] with 0 < T <= 10 s");
  if (s.B[0][0] != period * period / 2) throw SystemError("$.system.B: B[0][0] must be T^2/2 for T = B[1][0]");
  if (s.A[0][1] != period * (1 + leak) / 2) throw SystemError("$.system.A: A[0][1] must be T(1+l)/2 for T = B[1][0], l = A[1][1]");
  return {NearestDouble(period), NearestDouble(leak)};
}

CascadeConfig ParseCascadeConfig(const std::string& text, const std::filesystem::path& directory) {
  json root = friction::ParseConfigJson(text);
  friction::AllowedKeys(root, "$", {"qsc_cascade", "testbed", "load", "supervisor", "inner_controllers", "trials", "run_in", "hold", "measurement"});
  if (!root.contains("qsc_cascade") || root["qsc_cascade"] != 1) throw ConfigError("$.qsc_cascade: expected 1 (format version)");
  CascadeConfig c;
  if (root.contains("testbed")) {
    if (!root["testbed"].is_string()) throw ConfigError("$.testbed: expected the path of a testbed config");
    const std::filesystem::path testbed = directory / root["testbed"].get<std::string>();
    try {
      c.testbed = friction::ReadTestbedConfig(testbed);
    } catch (const ConfigError& e) {
      throw ConfigError("$.testbed: " + testbed.string() + ": " + e.what());
    }
  }
  if (root.contains("load")) {
    if (!root["load"].is_boolean()) throw ConfigError("$.load: expected true or false");
    c.load = root["load"].get<bool>();
  }
  if (!root.contains("supervisor") || !root["supervisor"].is_string())
    throw ConfigError("$.supervisor: expected the path of the supervisor's spec");
  c.supervisor_spec = directory / root["supervisor"].get<std::string>();
  if (root.contains("inner_controllers")) {
    const json& list = root["inner_controllers"];
    if (!list.is_array() || list.empty() || list.size() > 3) throw ConfigError("$.inner_controllers: expected 1 to 3 names");
    c.inner.clear();
    for (std::size_t i = 0; i < list.size(); ++i) {
      const ControllerKind kind = ParseKind(list[i], "$.inner_controllers[" + std::to_string(i) + "]");
      if (std::find(c.inner.begin(), c.inner.end(), kind) != c.inner.end())
        throw ConfigError("$.inner_controllers[" + std::to_string(i) + "]: named twice");
      c.inner.push_back(kind);
    }
  }
  if (root.contains("trials")) {
    const json& t = root["trials"];
    friction::AllowedKeys(t, "$.trials", {"random", "seed"});
    c.random_trials = static_cast<std::uint32_t>(Count(t, "$.trials", "random", c.random_trials, 100000));
    c.seed = Count(t, "$.trials", "seed", c.seed, std::uint64_t{1} << 52);
  }
  c.run_in = friction::Positive(root, "$", "run_in", c.run_in);
  c.hold = friction::Positive(root, "$", "hold", c.hold, true);
  if (c.run_in > 60) throw ConfigError("$.run_in: at most 60 s");
  if (c.hold > 600) throw ConfigError("$.hold: at most 600 s");
  if (root.contains("measurement")) {
    const json& m = root["measurement"];
    friction::AllowedKeys(m, "$.measurement", {"sequences", "duration", "seed", "margin"});
    c.measurement.sequences = static_cast<std::uint32_t>(Count(m, "$.measurement", "sequences", c.measurement.sequences, 100000));
    if (c.measurement.sequences < 3)
      throw ConfigError("$.measurement.sequences: at least 3 (the two extreme levels and their alternation come first)");
    c.measurement.duration = friction::Positive(m, "$.measurement", "duration", c.measurement.duration);
    if (c.measurement.duration > 600) throw ConfigError("$.measurement.duration: at most 600 s");
    c.measurement.seed = Count(m, "$.measurement", "seed", c.measurement.seed, std::uint64_t{1} << 52);
    c.measurement.margin = friction::Positive(m, "$.measurement", "margin", c.measurement.margin);
    if (c.measurement.margin < 1 || c.measurement.margin > 100) throw ConfigError("$.measurement.margin: expected 1 to 100");
  }
  return c;
}

CascadeConfig ReadCascadeConfig(const std::filesystem::path& path) {
  return ParseCascadeConfig(friction::ConfigText(path), path.parent_path());
}

Supervisor LoadSupervisor(const std::filesystem::path& spec, const std::filesystem::path& table_path) {
  Supervisor s;
  s.system = ReadSystem(spec);
  s.generator = GeneratorOf(s.system.exact);
  auto table = ReadAnyController(table_path);
  if (!std::holds_alternative<MemoryTable>(table))
    throw TableError("the supervisor needs a memory table (memory >= 2): it does not see the velocity");
  s.table = std::move(std::get<MemoryTable>(table));
  CheckTableFitsSystem(s.system, s.table);
  if (s.table.objective == "reach")
    throw TableError("a reach table promises no H after its steps; the cascade needs practical_stability or invariance");
  return s;
}

namespace {

void CheckTiming(const CascadeConfig& config, const Generator& generator) {
  const double samples = generator.period * config.testbed.loop.sample_rate;
  if (std::abs(samples - std::round(samples)) > 1e-9 * samples || std::round(samples) < 1)
    throw ConfigError("$.testbed: the supervisor's period T = " + Significant(generator.period, 9) +
                      " s is not a whole number of inner-loop samples (loop.sample_rate)");
}

}  // namespace

CascadeResult RunCascade(const CascadeConfig& config, const Supervisor& supervisor, unsigned threads) {
  CheckTiming(config, supervisor.generator);
  CascadeResult result;
  result.starts = Starts(supervisor.system.J, config.random_trials, config.seed);
  const std::size_t count = result.starts.size();
  const std::size_t traced = std::min<std::size_t>(count, 6);  // the corners and two random starts
  for (ControllerKind kind : config.inner) {
    InnerLoopResult r;
    r.kind = kind;
    r.trials.resize(count);
    std::vector<Trace> traces(traced);
    std::vector<std::unique_ptr<InnerLoop>> loops;
    for (unsigned w = 0; w < std::max(1u, threads); ++w)
      loops.push_back(std::make_unique<InnerLoop>(config, supervisor.system, supervisor.generator, kind));
    Parallel(count, threads, [&](unsigned w, std::size_t i) {
      r.trials[i] = SuperviseTrial(*loops[w], supervisor, result.starts[i], config.hold, i < traced ? &traces[i] : nullptr);
    });
    for (std::size_t i = 0; i < count; ++i)
      if (!r.trials[i].violation.empty()) {
        ++r.violations;
        if (!r.first_violation) r.first_violation = i;
      }
    for (std::size_t i = 0; i < traced; ++i) r.traced.push_back(i);
    r.traces = std::move(traces);
    if (r.first_violation && *r.first_violation >= traced) {  // trace it too: the runs are deterministic
      r.traces.emplace_back();
      SuperviseTrial(*loops[0], supervisor, result.starts[*r.first_violation], config.hold, &r.traces.back());
      r.traced.push_back(*r.first_violation);
    }
    result.inner.push_back(std::move(r));
  }
  return result;
}

std::vector<Measurement> MeasureDisturbance(const CascadeConfig& config, const LinearSystem& system, unsigned threads) {
  const Generator generator = GeneratorOf(system.exact);
  CheckTiming(config, generator);
  const MeasurementConfig& m = config.measurement;
  const auto periods = static_cast<std::uint32_t>(std::ceil(m.duration / generator.period - 1e-9));
  double lowest = system.inputs.front()[0], highest = lowest;
  for (const std::vector<double>& u : system.inputs) {
    lowest = std::min(lowest, u[0]);
    highest = std::max(highest, u[0]);
  }
  // Sequence 0 stays at the highest level, 1 at the lowest, 2 alternates; the others are random.
  const std::vector<ModelState> starts = Starts(system.J, m.sequences, m.seed);
  std::vector<Measurement> out;
  for (ControllerKind kind : config.inner) {
    std::vector<RunStats> stats(m.sequences);
    std::vector<std::unique_ptr<InnerLoop>> loops;
    for (unsigned w = 0; w < std::max(1u, threads); ++w) loops.push_back(std::make_unique<InnerLoop>(config, system, generator, kind));
    Parallel(m.sequences, threads, [&](unsigned w, std::size_t s) {
      std::mt19937_64 rng(m.seed * 1000003 + s);
      const ModelState start = s < 3 ? ModelState{0, 0} : starts[4 + s];
      stats[s] = loops[w]->Run(start, [&](std::uint32_t j, double, const ModelState&, double) -> std::optional<double> {
        if (j == periods) return std::nullopt;
        if (s == 0) return highest;
        if (s == 1) return lowest;
        if (s == 2) return j % 2 ? lowest : highest;
        return system.inputs[static_cast<std::size_t>(rng() % system.inputs.size())][0];
      }, nullptr);
    });
    Measurement r;
    r.kind = kind;
    r.sequences = m.sequences;
    for (const RunStats& s : stats) {
      r.max_error = std::max(r.max_error, s.max_error);
      r.max_error_rate = std::max(r.max_error_rate, s.max_error_rate);
      for (std::size_t i = 0; i < 2; ++i) r.max_w[i] = std::max(r.max_w[i], s.max_w[i]);
    }
    for (std::size_t i = 0; i < 2; ++i) r.suggested[i] = RoundUp(m.margin * r.max_w[i], 2);
    out.push_back(r);
  }
  return out;
}

}  // namespace qsc::runtime::cascade
