// qsc-synth: argument parsing and exit codes only; the work is in qsc::synth.

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "qsc/synth/report.hpp"
#include "qsc/synth/synthesis.hpp"

namespace {

namespace synth = qsc::synth;

enum ExitCode : int {
  kRealizable = 0,
  kUnrealizable = 10,
  kUsage = 64,
  kInvalidSpec = 65,
  kUnreadable = 66,
  kInternal = 70,
  kCannotWrite = 73,
};

void PrintSizes(const synth::Spec& spec) {
  const auto k = synth::InnerCells(spec.K, spec.step, spec.offset);
  const auto h = synth::InnerCells(spec.H, spec.step, spec.offset);
  const auto j = synth::OuterCells(spec.J, spec.step, spec.offset);
  std::cout << "spec " << (spec.name.empty() ? "(unnamed)" : spec.name) << ": n = " << spec.n()
            << ", m = " << spec.m() << ", " << spec.inputs.size() << " inputs, objective "
            << synth::ObjectiveName(spec.objective) << (spec.disturbance ? ", with disturbance" : "") << "\n"
            << "K cells: " << k.Count().get_str() << "\nH cells: " << h.Count().get_str()
            << "\nJ cells: " << j.Count().get_str() << "\npairs: "
            << synth::Integer(k.Count() * static_cast<unsigned long>(spec.inputs.size())).get_str() << "\n";
}

int RunCheck(const std::string& spec_path) {
  PrintSizes(synth::ReadSpec(spec_path));
  return kRealizable;
}

int RunSynth(const std::string& spec_path, const std::string& out_dir, unsigned threads, bool certify) {
  const synth::Spec spec = synth::ReadSpec(spec_path);
  synth::SynthesisOptions options;
  options.abstraction.threads = threads;
  options.certify = certify;
  const bool terminal = ::isatty(STDERR_FILENO) != 0;
  if (terminal) {
    options.phase = [](const std::string& name) { std::cerr << "\r\033[K" << name << "..." << std::flush; };
    options.abstraction.progress = [](std::uint64_t done, std::uint64_t total) {
      std::cerr << "\r\033[Kabstraction " << (total ? 100 * done / total : 100) << "% (" << done << " / "
                << total << " cells)" << std::flush;
    };
  }
  const synth::SynthesisResult result = synth::Synthesize(spec, options);
  if (terminal) std::cerr << "\r\033[K";
  // A controller the checker rejects is not handed out: only the report, which says why.
  const bool rejected = result.certificate_checked && !result.certificate.ok;
  std::vector<std::pair<std::string, std::string>> files;
  if (!rejected) files.emplace_back("controller.json", qsc::runtime::ControllerJson(result.table));
  files.emplace_back("report.json", synth::ReportJson(spec, result));
  synth::WriteFilesAtomically(out_dir, files);
  std::cout << synth::Status(result) << ": basin " << result.table.entries.size() << " of " << result.sets.k_cells
            << " K cells, " << result.sets.j_cells_outside_basin << " J cells outside; certificate "
            << (result.certificate_checked ? (result.certificate.ok ? "ok" : "FAILED: " + result.certificate.failure)
                                           : std::string("not run"))
            << "\n";
  if (rejected) {
    std::cerr << "qsc-synth: internal error: the synthesized controller failed its certificate; "
                 "controller.json not written\n";
    return kInternal;
  }
  return result.realizable ? kRealizable : kUnrealizable;
}

int RunCertify(const std::string& spec_path, const std::string& controller_path) {
  const synth::Spec spec = synth::ReadSpec(spec_path);
  qsc::runtime::ControllerTable table;
  try {
    table = qsc::runtime::ReadControllerJson(controller_path);
  } catch (const qsc::runtime::TableUnreadable& e) {
    std::cerr << "qsc-synth: " << e.what() << "\n";
    return kUnreadable;
  } catch (const qsc::runtime::TableError& e) {
    std::cerr << "qsc-synth: invalid controller " << controller_path << ": " << e.what() << "\n";
    return kInvalidSpec;
  }
  const synth::Certificate certificate = synth::Certify(spec, table);
  if (!certificate.solves_spec()) {
    std::cout << "certificate FAILED: " << certificate.failure << "\n";
    return kUnrealizable;
  }
  std::cout << "certificate ok: " << certificate.entries << " entries, " << certificate.transitions
            << " closed-loop transitions, " << certificate.linear_programs << " exact LPs, max steps "
            << (certificate.max_steps ? std::to_string(*certificate.max_steps) : std::string("-")) << ", "
            << certificate.unbounded_entries << " entries without a step bound; all " << certificate.j_cells
            << " J cells covered\n";
  return kRealizable;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"qsc-synth: exact symbolic controller synthesis under assigned I/O quantization"};
  app.require_subcommand(1);
  std::string spec_path, out_dir, controller_path;
  unsigned threads = 0;
  bool no_certify = false;

  CLI::App* check = app.add_subcommand("check", "Validate a spec and print its sizes");
  check->add_option("SPEC", spec_path, "Spec file (qsc: 1)")->required();

  CLI::App* synth_cmd = app.add_subcommand("synth", "Synthesize and certify a controller");
  synth_cmd->add_option("SPEC", spec_path, "Spec file (qsc: 1)")->required();
  synth_cmd->add_option("-o,--output", out_dir, "Output directory")->required();
  synth_cmd->add_option("--threads", threads, "Threads for the abstraction (0: all cores)");
  synth_cmd->add_flag("--no-certify", no_certify, "Skip the independent certificate");

  CLI::App* certify = app.add_subcommand("certify", "Check a controller table against a spec");
  certify->add_option("SPEC", spec_path, "Spec file (qsc: 1)")->required();
  certify->add_option("CONTROLLER", controller_path, "controller.json")->required();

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
    if (check->parsed()) return RunCheck(spec_path);
    if (synth_cmd->parsed()) return RunSynth(spec_path, out_dir, threads, !no_certify);
    if (certify->parsed()) return RunCertify(spec_path, controller_path);
  } catch (const synth::SpecError& e) {
    std::cerr << "qsc-synth: invalid spec " << spec_path << ": " << e.what() << "\n";
    return kInvalidSpec;
  } catch (const synth::UnreadableInput& e) {
    std::cerr << "qsc-synth: " << e.what() << "\n";
    return kUnreadable;
  } catch (const synth::OutputError& e) {
    std::cerr << "qsc-synth: " << e.what() << "\n";
    return kCannotWrite;
  } catch (const std::bad_alloc&) {
    std::cerr << "qsc-synth: out of memory\n";
    return kInternal;
  } catch (const std::exception& e) {
    std::cerr << "qsc-synth: internal error: " << e.what() << "\n";
    return kInternal;
  }
  return kUsage;
}
