#pragma once
/// The four experiments of the paper on the simulated rotor testbed, configured by a JSON file
/// (specs/rotor_testbed.json), with results.json, CSV time series and report.html.

#include <array>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "qsc/runtime/friction/experiment.hpp"

namespace qsc::runtime::friction {

/// Defaults: the shipped specs/rotor_testbed.json (the paper's rotor with the assumed friction
/// parameters and the gains chosen for them; README "Friction testbed" says why).
struct TestbedConfig {
  PlantConfig plant = [] {
    PlantConfig p;
    p.makkar.gamma = {5, 100, 10, 32, 200, 10};  // without load
    return p;
  }();
  std::array<double, 6> gamma_load{10, 100, 10, 75, 200, 20};
  LoopConfig loop;
  Gains gains = [] {  // experiment 1
    Gains g;
    g.model_based.kc = 32;  // γ4 and γ6 of the unloaded friction
    g.model_based.kv = 10;
    return g;
  }();
  Gains gains_load = [] {  // experiment 2 (and 3)
    Gains g;
    g.model_based.kc = 75;  // γ4 and γ6 of the loaded friction
    g.model_based.kv = 20;
    g.proposed.beta = 115;  // the bound (20) on β grows 2.3-fold with the loaded friction
    return g;
  }();
  std::array<double, 6> fit_initial{1, 50, 5, 10, 50, 1};  // experiment 4 starting point
};

/// One controller's published row: RMS tracking error [deg] and RMS torque [N·m].
struct PublishedResult {
  double rms_error_deg = 0, rms_torque = 0;
};

/// One of the paper's tables, per controller.
struct PublishedTable {
  PublishedResult pd, model_based, proposed;
};

/// Tables I (no load, experiment 1) and II (load, experiment 2) of C. Makkar, G. Hu, W. G. Sawyer and
/// W. E. Dixon, "Lyapunov-Based Tracking Control in the Presence of Uncertain Nonlinear
/// Parameterizable Friction": the published reference that results.json and report.html set
/// beside the simulation.
inline constexpr PublishedTable kPaperTableI{{0.74, 33.77}, {0.051, 37.28}, {0.012, 32.11}};
inline constexpr PublishedTable kPaperTableII{{1.84, 83.38}, {0.12, 103.87}, {0.019, 73.96}};

/// A config that is malformed or out of range; the message names the JSON path.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Throws ConfigError (also when the file cannot be read: the message starts "cannot open").
TestbedConfig ReadTestbedConfig(const std::filesystem::path& path);
TestbedConfig ParseTestbedConfig(const std::string& json_text);

struct ControllerRuns {
  TrackingRun pd, model_based, proposed;
};

struct FitResult {
  std::array<double, 6> gamma{};
  double rms_residual = 0;
  int iterations = 0;
  double rms_fit_minus_true = 0;  // over the velocities seen
};

struct TestbedResults {
  std::map<int, bool> ran;  // experiment -> run
  ControllerRuns exp1, exp2;
  TrackingRun exp3_unloaded;           // proposed, Exp 2's gains, no load
  std::vector<double> net_load_friction;  // μ(Exp 2) − μ(Exp 1 with Exp 2's gains)
  FitResult fit;
};

/// Runs the selected experiments (1..4; 0 = all). Experiment 3 needs runs of 1 and 2 and does them.
TestbedResults RunExperiments(const TestbedConfig& config, int experiment);

/// Fits the six γ of model (2) to (velocity, friction) samples by Levenberg–Marquardt.
FitResult FitMakkarModel(const std::vector<double>& velocity, const std::vector<double>& friction,
                         const std::array<double, 6>& initial);

std::string ResultsJson(const TestbedConfig& config, const TestbedResults& results);
std::string ReportHtml(const TestbedConfig& config, const TestbedResults& results);
/// CSV files (name, content): time series per experiment and controller.
std::vector<std::pair<std::string, std::string>> TimeSeriesCsv(const TestbedResults& results);

}  // namespace qsc::runtime::friction
