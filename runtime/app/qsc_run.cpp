// qsc-run: argument parsing and exit codes only; the work is in qsc::runtime.

#include <CLI/CLI.hpp>
#include <iostream>

#include "qsc/runtime/atomic_write.hpp"
#include "qsc/runtime/closed_loop.hpp"
#include "qsc/runtime/simulation_report.hpp"
#include "qsc/runtime/table_binary.hpp"

namespace {

namespace runtime = qsc::runtime;

enum ExitCode : int { kOk = 0, kViolation = 10, kUsage = 64, kInvalid = 65, kUnreadable = 66, kInternal = 70, kCannotWrite = 73 };

int RunSimulate(const std::string& spec_path, const std::string& controller_path, const runtime::SimulationOptions& options,
                const std::string& out_dir) {
  runtime::LinearSystem system;
  try {
    system = runtime::ReadSystem(spec_path);
  } catch (const runtime::SystemError& e) {
    std::cerr << "qsc-run: " << spec_path << ": " << e.what() << "\n";
    return std::string(e.what()).rfind("cannot open", 0) == 0 ? kUnreadable : kInvalid;
  }
  const runtime::ControllerTable table = runtime::ReadController(controller_path);
  if (table.step.size() != system.n() || (!table.inputs.empty() && table.inputs[0].size() != system.m())) {
    std::cerr << "qsc-run: the controller's grid or alphabet does not fit the spec's dimensions\n";
    return kInvalid;
  }
  const runtime::SimulationResult result = runtime::Simulate(system, table, options);
  runtime::WriteFilesAtomically(out_dir, {{"simulation.json", runtime::SimulationJson(system, table, result)},
                                          {"simulation.html", runtime::SimulationHtml(system, table, result)}});
  std::cout << result.trials << " runs of " << result.steps << " steps: " << result.violations << " violations"
            << "; largest steps seen " << result.max_steps_seen << " (certified " << result.certified_max_steps << ")";
  if (result.first_violation)
    std::cout << "; first: run " << result.first_violation->trial << ", step " << result.first_violation->step << ": "
              << result.first_violation->what;
  std::cout << "\n";
  return result.violations == 0 ? kOk : kViolation;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"qsc-run: run qsc controller tables on the concrete system"};
  app.require_subcommand(1);
  std::string spec_path, controller_path, out_dir;
  runtime::SimulationOptions options;
  CLI::App* simulate = app.add_subcommand("simulate", "Closed-loop simulation of a controller table on its spec");
  simulate->add_option("SPEC", spec_path, "Spec file (qsc: 1)")->required();
  simulate->add_option("CONTROLLER", controller_path, "controller.json or controller.qsct")->required();
  simulate->add_option("--trials", options.trials, "Initial states drawn in J (corners, lower cell faces, random)")
      ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{100000000}));
  simulate->add_option("--steps", options.steps, "Steps per run (0: certified max steps + 20)");
  simulate->add_option("--seed", options.seed, "Random seed");
  simulate->add_option("-o,--output", out_dir, "Output directory (simulation.json, simulation.html)")->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kUsage;
  }
  try {
    if (simulate->parsed()) return RunSimulate(spec_path, controller_path, options, out_dir);
  } catch (const runtime::TableUnreadable& e) {
    std::cerr << "qsc-run: " << e.what() << "\n";
    return kUnreadable;
  } catch (const runtime::TableError& e) {
    std::cerr << "qsc-run: invalid controller " << controller_path << ": " << e.what() << "\n";
    return kInvalid;
  } catch (const runtime::OutputError& e) {
    std::cerr << "qsc-run: " << e.what() << "\n";
    return kCannotWrite;
  } catch (const std::exception& e) {
    std::cerr << "qsc-run: internal error: " << e.what() << "\n";
    return kInternal;
  }
  return kUsage;
}
