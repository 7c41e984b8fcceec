// qsc-run: argument parsing and exit codes only; the work is in qsc::runtime.

#include <CLI/CLI.hpp>
#include <chrono>
#include <iostream>
#include <optional>
#include <variant>

#include "qsc/runtime/base/atomic_write.hpp"
#include "qsc/runtime/base/command_line.hpp"
#include "qsc/runtime/base/exit_codes.hpp"
#include "qsc/runtime/base/interruption.hpp"
#include "qsc/runtime/base/progress.hpp"
#include "qsc/runtime/cascade/cascade_report.hpp"
#include "qsc/runtime/friction/testbed.hpp"
#include "qsc/runtime/reports/simulation_report.hpp"
#include "qsc/runtime/simulation/closed_loop.hpp"
#include "qsc/runtime/tables/memory_table.hpp"
#include "qsc/runtime/tables/table_binary.hpp"

namespace {

namespace runtime = qsc::runtime;

using namespace runtime::exit_code;

void SayWaiting(const std::string& message) { std::cerr << "qsc-run: " << message << std::endl; }

/// A memoryless or a memory table (controller.json or .qsct), by content.
int RunSimulate(const std::string& spec_path, const std::string& controller_path, const runtime::SimulationOptions& options,
                const std::string& out_dir) {
  runtime::LinearSystem system;
  try {
    system = runtime::ReadSystem(spec_path);
  } catch (const runtime::SystemError& e) {  // worded as qsc-synth's spec errors
    const bool unreadable = std::string(e.what()).rfind("cannot open", 0) == 0;
    std::cerr << "qsc-run: " << (unreadable ? "" : "invalid spec " + spec_path + ": ") << e.what() << "\n";
    return unreadable ? kUnreadable : kInvalidInput;
  }
  const auto table = runtime::ReadAnyController(controller_path);
  runtime::ProgressLine progress;
  runtime::SimulationOptions run = options;
  if (progress.active()) run.progress = [&](std::uint64_t done, std::uint64_t total) { progress.Update(done, total); };
  const runtime::SimulationResult result = std::visit(
      [&](const auto& t) {
        for (const std::string& warning : runtime::CheckTableFitsSystem(system, t))
          std::cerr << "qsc-run: warning: " << warning << "\n";
        runtime::SimulationResult r;
        progress.Phase("simulation", "runs");  // after the warnings: the line then owns the terminal
        if constexpr (std::is_same_v<std::decay_t<decltype(t)>, runtime::MemoryTable>)
          r = runtime::SimulateMemory(system, t, run);
        else
          r = runtime::Simulate(system, t, run);
        progress.Finish();
        runtime::WriteFilesAtomically(out_dir, {{"simulation.json", runtime::SimulationJson(system, t, r)},
                                                {"simulation.html", runtime::SimulationHtml(system, t, r)}});
        return r;
      },
      table);
  if (result.trials == 0) {
    std::cout << "no initial state of J has an entry in the table: 0 runs (" << result.skipped_outside_table
              << " initial states skipped)\n";
    return kNotSatisfied;
  }
  std::cout << result.trials << " runs of " << result.steps << " steps";
  // Starts whose cell has no entry are not run: a sound table that does not cover J says so here.
  if (result.skipped_outside_table > 0)
    std::cout << " (" << result.skipped_outside_table << " of " << result.trials + result.skipped_outside_table
              << " initial states in J skipped: their cell has no entry)";
  std::cout << ": " << result.violations << " violations, "
            << result.numerical_artefacts << " numerical artefacts (flagged in double, not confirmed by the exact replay)"
            << "; largest steps seen " << result.max_steps_seen << " (certified " << result.certified_max_steps << ")";
  if (result.first_violation)
    std::cout << "; first: run " << result.first_violation->trial << ", step " << result.first_violation->step << ": "
              << result.first_violation->what;
  std::cout << "\n";
  return result.violations == 0 ? kOk : kNotSatisfied;
}

int RunFriction(const std::string& config_path, int experiment, const std::string& out_dir, bool bench) {
  namespace fr = runtime::friction;
  fr::TestbedConfig config;
  try {
    if (!config_path.empty()) config = fr::ReadTestbedConfig(config_path);
  } catch (const fr::ConfigError& e) {
    std::cerr << "qsc-run friction: " << config_path << ": " << e.what() << "\n";
    return std::string(e.what()).rfind("cannot open", 0) == 0 ? kUnreadable : kInvalidInput;
  }
  if (bench) {
    // Cost of one controller update, and of one simulated second (1000 samples with the plant).
    const fr::RotorModel model(config.plant.motor_inertia, config.plant.disk_mass, config.plant.disk_radius);
    const fr::PaperTrajectory trajectory;
    fr::TrackingController controller;
    controller.Configure(fr::ControllerKind::kProposed, config.gains, model, trajectory, 1.0 / config.loop.sample_rate);
    Eigen::VectorXd q(1);
    const long calls = 2000000;
    double sink = 0;
    const auto start = std::chrono::steady_clock::now();
    for (long k = 0; k < calls; ++k) {
      q(0) = 1e-5 * static_cast<double>(k % 1000);
      sink += controller.Update(static_cast<double>(k) * 1e-3, q)(0);
    }
    const double update_ns =
        std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - start).count() / calls;
    fr::LoopConfig loop = config.loop;
    loop.duration = 40;
    const auto sim_start = std::chrono::steady_clock::now();
    const fr::TrackingRun run = fr::Simulate(config.plant, loop, fr::ControllerKind::kProposed, config.gains);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - sim_start).count();
    std::cout << "update: " << update_ns << " ns per call (" << calls << " calls; checksum " << sink << ")\n"
              << "simulation: " << seconds / loop.duration * 1e3 << " ms per simulated second (" << seconds
              << " s for a 40 s run with " << loop.substeps << " RK4 substeps per sample; RMS error "
              << run.rms_error_deg << " deg)\n";
    return kOk;
  }
  const fr::TestbedResults results = fr::RunExperiments(config, experiment);
  std::vector<std::pair<std::string, std::string>> files = fr::TimeSeriesCsv(results);
  files.emplace_back("results.json", fr::ResultsJson(config, results));
  files.emplace_back("report.html", fr::ReportHtml(config, results));
  runtime::WriteFilesAtomically(out_dir, files);
  auto line = [](const char* name, const fr::ControllerRuns& r, const fr::PublishedTable& paper) {
    std::cout << name << ": RMS error [deg] PD " << r.pd.rms_error_deg << " (paper " << paper.pd.rms_error_deg
              << "), model-based " << r.model_based.rms_error_deg << " (" << paper.model_based.rms_error_deg << "), proposed "
              << r.proposed.rms_error_deg << " (" << paper.proposed.rms_error_deg << "); RMS torque [N m] PD " << r.pd.rms_torque
              << " (" << paper.pd.rms_torque << "), model-based " << r.model_based.rms_torque << " ("
              << paper.model_based.rms_torque << "), proposed " << r.proposed.rms_torque << " (" << paper.proposed.rms_torque
              << "); identification RMS(mu - f)/RMS(f) = " << r.proposed.rms_mu_minus_f / r.proposed.rms_f << "\n";
  };
  if (results.ran.count(1)) line("experiment 1", results.exp1, fr::kPaperTableI);
  if (results.ran.count(2)) line("experiment 2", results.exp2, fr::kPaperTableII);
  if (results.ran.count(4)) {
    std::cout << "experiment 4: gamma fit";
    for (double g : results.fit.gamma) std::cout << " " << g;
    std::cout << ", RMS residual " << results.fit.rms_residual << "\n";
  }
  return kOk;
}

int RunCascade(const std::string& config_path, const std::string& controller_path, bool measure, unsigned threads,
               const std::string& out_dir) {
  namespace cc = runtime::cascade;
  cc::CascadeConfig config;
  try {
    config = cc::ReadCascadeConfig(config_path);
  } catch (const runtime::friction::ConfigError& e) {
    std::cerr << "qsc-run cascade: " << config_path << ": " << e.what() << "\n";
    // The config, or the testbed file it names ("$.testbed: <file>: cannot open <file>").
    const std::string message = e.what();
    return message.rfind("cannot open", 0) == 0 || message.find(": cannot open ") != std::string::npos ? kUnreadable
                                                                                                        : kInvalidInput;
  }
  const std::string spec = config.supervisor_spec.string();
  try {
    if (measure) {
      const runtime::LinearSystem system = runtime::ReadSystem(config.supervisor_spec);
      const std::vector<cc::Measurement> measured = cc::MeasureDisturbance(config, system, threads);
      runtime::WriteFilesAtomically(out_dir, {{"disturbance.json", cc::DisturbanceJson(config, system, measured)}});
      for (const cc::Measurement& m : measured)
        std::cout << cc::ControllerName(m.kind) << ": " << m.sequences << " symbol sequences: |e| <= " << m.max_error
                  << " deg, |e'| <= " << m.max_error_rate << " deg/s; realised |w| <= (" << m.max_w[0] << ", " << m.max_w[1]
                  << "); with margin "
                  << config.measurement.margin << ": W = [-" << m.suggested[0] << ", " << m.suggested[0] << "] x [-"
                  << m.suggested[1] << ", " << m.suggested[1] << "]\n";
      return kOk;
    }
    const cc::Supervisor supervisor = cc::LoadSupervisor(config.supervisor_spec, controller_path);
    const cc::CascadeResult result = cc::RunCascade(config, supervisor, threads);
    runtime::WriteFilesAtomically(out_dir, {{"cascade.json", cc::CascadeJson(config, supervisor, result)},
                                            {"cascade.html", cc::CascadeHtml(config, supervisor, result)}});
    bool all_hold = true;
    for (const cc::InnerLoopResult& r : result.inner) {
      std::cout << cc::ControllerName(r.kind) << ": " << r.trials.size() << " trials, " << r.violations << " violations";
      if (r.first_violation) {
        const cc::Trial& t = r.trials[*r.first_violation];
        std::cout << " (first: trial " << *r.first_violation << " at " << t.violation_time << " s: " << t.violation << " at ("
                  << t.violation_state[0] << " deg, " << t.violation_state[1] << " deg/s))";
      }
      std::cout << ": guarantee " << (r.guarantee_holds() ? "holds" : "broken") << "\n";
      all_hold = all_hold && r.guarantee_holds();
    }
    return all_hold ? kOk : kNotSatisfied;
  } catch (const runtime::SystemError& e) {
    std::cerr << "qsc-run cascade: " << spec << ": " << e.what() << "\n";
    return std::string(e.what()).rfind("cannot open", 0) == 0 ? kUnreadable : kInvalidInput;
  } catch (const runtime::friction::ConfigError& e) {
    std::cerr << "qsc-run cascade: " << config_path << ": " << e.what() << "\n";
    return kInvalidInput;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"qsc-run: run qsc controller tables on the concrete system", "qsc-run"};
  app.option_defaults()->always_capture_default();  // --help shows every default
  app.require_subcommand(1);
  runtime::AddVersionFlag(app, QSC_VERSION, "build " + std::string(QSC_BUILD_TYPE));
  std::string spec_path, controller_path, out_dir;
  runtime::SimulationOptions options;
  CLI::App* simulate = app.add_subcommand("simulate", "Closed-loop simulation of a controller table on its spec");
  simulate->add_option("SPEC", spec_path, "Spec file (qsc: 1)")->required();
  simulate->add_option("CONTROLLER", controller_path, "controller.json or controller.qsct (memoryless or memory L)")->required();
  simulate->add_option("--trials", options.trials, "Initial states drawn in J (corners, lower cell faces, random)")
      ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{100000000}));
  // CLI11 would wrap a negative number into the unsigned range (--seed -1 as 2^64 - 1).
  const CLI::Validator non_negative(
      [](std::string& text) { return text.find('-') == std::string::npos ? std::string() : "must not be negative: " + text; },
      "NON-NEGATIVE");
  simulate->add_option("--steps", options.steps, "Steps per run (0: certified max steps + 20)")->check(non_negative);
  simulate->add_option("--seed", options.seed, "Random seed")->check(non_negative);
  simulate->add_option("-o,--output", out_dir, "Output directory (simulation.json, simulation.html)")->required();
  std::string friction_config;
  int experiment = 0;
  bool bench = false;
  CLI::App* friction = app.add_subcommand("friction", "The friction-identifying tracking loop: the paper's experiments");
  friction->add_option("--config", friction_config, "Testbed config (e.g. specs/rotor_testbed.json; default: built-in)");
  friction->add_option("--experiment", experiment, "1..4, 0 = all")->check(CLI::Range(0, 4));
  friction->add_option("-o,--output", out_dir, "Output directory (results.json, CSV, report.html)");
  friction->add_flag("--bench", bench, "Time one controller update and one simulated second");
  std::string cascade_config;
  bool measure = false;
  unsigned threads = 2;
  CLI::App* cascade = app.add_subcommand("cascade", "A memory-L supervisor over the friction-identifying tracking loop");
  cascade->add_option("CONFIG", cascade_config, "Cascade config (e.g. examples/cascade_rotor/cascade.json)")->required();
  cascade->add_option("--controller", controller_path, "The supervisor's table (controller.qsct or controller.json)");
  cascade->add_flag("--measure-w", measure, "Measure the inner loops' disturbance W instead (disturbance.json)");
  cascade->add_option("--threads", threads, "Threads")->check(CLI::Range(1u, 256u));
  cascade->add_option("-o,--output", out_dir, "Output directory (cascade.json, cascade.html; disturbance.json)")->required();
  double timeout = 0;
  for (CLI::App* command : {simulate, friction, cascade})
    command->add_option("--timeout", timeout, "Stop after this many seconds, writing nothing (exit 124; 0: no limit)")
        ->check(CLI::NonNegativeNumber);
  if (const auto code = runtime::ParseCommandLine(app, argc, argv, [&] {
        if (friction->parsed() && !bench && out_dir.empty()) throw CLI::RequiredError("--output");
        if (cascade->parsed() && !measure && controller_path.empty()) throw CLI::RequiredError("--controller");
      }))
    return *code;
  runtime::StopCleanlyOnSignals("qsc-run", timeout > 0 ? std::optional(timeout) : std::nullopt);
  try {
    // The output directory is checked and taken before any work, until the outputs are in place.
    std::optional<runtime::OutputDirectoryLock> output;
    if (simulate->parsed() || cascade->parsed() || (friction->parsed() && !bench)) output.emplace(out_dir, SayWaiting);
    if (simulate->parsed()) return RunSimulate(spec_path, controller_path, options, out_dir);
    if (friction->parsed()) return RunFriction(friction_config, experiment, out_dir, bench);
    if (cascade->parsed()) return RunCascade(cascade_config, controller_path, measure, threads, out_dir);
  } catch (const runtime::TableUnreadable& e) {
    std::cerr << "qsc-run: " << e.what() << "\n";
    return kUnreadable;
  } catch (const runtime::TableError& e) {
    std::cerr << "qsc-run: invalid controller " << controller_path << ": " << e.what() << "\n";
    return kInvalidInput;
  } catch (const runtime::OutputError& e) {
    std::cerr << "qsc-run: " << e.what() << "\n";
    return kCannotWrite;
  } catch (const std::exception& e) {
    std::cerr << "qsc-run: internal error: " << e.what() << "\n";
    return kInternal;
  }
  return kUsage;
}
