// qsc-synth: argument parsing and exit codes only; the work is in qsc::synth.

#include <gmp.h>
#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <iomanip>
#include <iostream>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "qsc/runtime/base/atomic_write.hpp"
#include "qsc/runtime/base/command_line.hpp"
#include "qsc/runtime/base/exit_codes.hpp"
#include "qsc/runtime/base/interruption.hpp"
#include "qsc/runtime/base/progress.hpp"
#include "qsc/synth/certificate/certify_memory.hpp"
#include "qsc/synth/certificate/distributed_certify.hpp"
#include "qsc/synth/distributed/distributed_synthesis.hpp"
#include "qsc/synth/model/memory_budget.hpp"
#ifdef QSC_HAVE_MPI
#include "qsc/synth/mpi/mpi_exchange.hpp"
#endif
#include "qsc/synth/outputs/outputs.hpp"
#include "qsc/synth/outputs/report.hpp"
#include "qsc/synth/pipeline/sweep.hpp"
#include "qsc/synth/pipeline/synthesis.hpp"

namespace {

namespace synth = qsc::synth;

using namespace qsc::runtime::exit_code;

void SayWaiting(const std::string& message) { std::cerr << "qsc-synth: " << message << std::endl; }

void PrintSizes(const synth::Spec& spec) {
  const auto k = synth::InnerCells(spec.K, spec.step, spec.offset);
  const auto h = synth::InnerCells(spec.H, spec.step, spec.offset);
  const auto j = synth::OuterCells(spec.J, spec.step, spec.offset);
  std::cout << "spec " << (spec.name.empty() ? "(unnamed)" : spec.name) << ": n = " << spec.n()
            << ", m = " << spec.m() << ", " << spec.inputs.size() << " inputs, objective "
            << synth::ObjectiveName(spec.objective) << (spec.disturbance ? ", with disturbance" : "")
            << (spec.memory > 1 ? ", memory " + std::to_string(spec.memory) : std::string()) << "\n"
            << "K cells: " << k.Count().get_str() << "\nH cells: " << h.Count().get_str()
            << "\nJ cells: " << j.Count().get_str() << "\npairs: "
            << synth::Integer(k.Count() * static_cast<unsigned long>(spec.inputs.size())).get_str() << "\n";
}

int RunCheck(const std::string& spec_path) {
  const synth::Spec spec = synth::ReadSpec(spec_path);
  PrintSizes(spec);
  if (const auto note = synth::JOutsideKNote(spec)) std::cout << "note: " << *note << "\n";
  return kOk;
}

std::string Text(const synth::Rational& x) {
  const std::string exact = synth::ToString(x);
  std::ostringstream out;
  out << synth::ToDouble(x);
  return out.str() == exact ? exact : exact + " (" + out.str() + ")";
}

std::string Text(const synth::RationalVector& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + Text(v[i]);
  return s + "]";
}

// A number of `analyze` as a person reads it: its decimal (6 significant digits) when that is the
// number, else "≈ decimal"; with `exact`, also the exact fraction (which report.json always has):
// full-precision data give fractions of 80 digits.
struct Readable {
  bool exact = false;

  // "0.875", or "≈ 2.80967" (with `exact`: "≈ 2.80967 (exactly 2809674836071919/1000000000000000)").
  std::string operator()(const synth::Rational& x) const {
    std::ostringstream out;
    out.precision(6);
    out << synth::ToDouble(x);
    const std::optional<synth::Rational> decimal = synth::ParseRational(out.str());
    if (decimal && *decimal == x) return out.str();
    return "≈ " + out.str() + (exact ? " (exactly " + synth::ToString(x) + ")" : std::string());
  }
  std::string operator()(const synth::RationalVector& v) const {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + (*this)(v[i]);
    return s + "]";
  }
  // After a name: "= 0.875" or "≈ 2.80967".
  std::string Is(const synth::Rational& x) const {
    const std::string text = (*this)(x);
    return text.rfind("≈ ", 0) == 0 ? text : "= " + text;
  }
};

int RunAnalyze(const std::string& spec_path, bool exact) {
  const synth::Spec spec = synth::ReadSpec(spec_path);
  const synth::Theory t = synth::Analyze(spec);
  const Readable text{exact};
  std::cout << "characteristic polynomial a (det(zI - A) = z^n + a[n-1] z^(n-1) + ... + a[0]): " << text(t.a)
            << "\nS = ||a||_1 " << text.Is(t.S) << ", |det A| " << text.Is(t.abs_det) << "\neigenvalues:";
  for (const auto& e : t.eigenvalues) std::cout << " " << e.real() << (e.imag() >= 0 ? "+" : "") << e.imag() << "i";
  std::cout << "\n";
  if (t.single_input) {
    std::cout << "controllable: " << (t.controllable ? "yes" : "no") << "\n";
    if (t.controllable)
      std::cout << "canonical coordinates: " << (t.canonical_coordinates ? "yes" : "no")
                << "; cond(T) = " << t.condition_T << (t.ill_conditioned ? " (ill-conditioned)" : "") << "\n"
                << "dead-beat gain k = " << text(t.k) << "\n";
    if (t.alphabet) std::cout << "alphabet: mu " << text.Is(t.alphabet->mu) << ", N = " << t.alphabet->N().get_str() << "\n";
    if (t.epsilon)
      std::cout << "epsilon = mu/2 + (1/2) sum |k_i| Delta_i " << text.Is(*t.epsilon) << "\nbox bound for t >= n: "
                << text(t.box_bound) << "\n";
    if (t.h_star)
      std::cout << "exact-state minimal invariant half-width " << text.Is(*t.exact_state_min_half_width)
                << "\nh* = (mu + Delta S)/2 " << text.Is(*t.h_star) << "\n";
    if (t.j_min)
      std::cout << "(J, K, H) = (H_j, H_j, H_h*) in n steps for " << text(*t.j_min) << " <= j <= " << text(*t.j_max) << "\n";
  }
  for (const std::string& note : t.notes) std::cout << "note: " << note << "\n";
  return kOk;
}

// Throws SpecError when the spec has no controller of the chosen method.
void CheckMethod(const synth::Spec& spec, const synth::SynthesisOptions& options) {
  if (options.method != synth::Method::kRounding) return;
  if (options.memory.value_or(spec.memory) > 1)
    throw synth::SpecError("$.synthesis.memory", "the rounding controller is memoryless: memory 1 only (--method rounding)");
  if (auto reason = synth::RoundingUnavailable(synth::Analyze(spec)))
    throw synth::SpecError("$.system", *reason + " (--method rounding)");
}

synth::SynthesisResult SynthesizeSpec(const synth::Spec& spec, const synth::SynthesisOptions& options) {
  CheckMethod(spec, options);
  return synth::Synthesize(spec, options);
}

void CertifySpec(const synth::Spec& spec, synth::SynthesisResult& result, const synth::StepProgress& progress) {
  synth::CertifyTable(spec, result, progress);
}

// A failure's exit code and message (one line, for standard error).
struct Failure {
  int code = kInternal;
  std::string message;
};

Failure FailureOf(const std::exception_ptr& error, const std::string& spec_path) {
  try {
    std::rethrow_exception(error);
  } catch (const synth::BudgetExceeded& e) {
    return {kInvalidInput, "qsc-synth: spec " + spec_path + " refused for its size: " + e.what() + "\n"};
  } catch (const synth::SpecError& e) {
    return {kInvalidInput, "qsc-synth: invalid spec " + spec_path + ": " + e.what() + "\n"};
  } catch (const synth::UnreadableInput& e) {
    return {kUnreadable, std::string("qsc-synth: ") + e.what() + "\n"};
  } catch (const qsc::runtime::OutputError& e) {
    return {kCannotWrite, std::string("qsc-synth: ") + e.what() + "\n"};
  } catch (const std::bad_alloc&) {
    return {kInternal, "qsc-synth: out of memory\n"};
  } catch (const std::exception& e) {
    return {kInternal, std::string("qsc-synth: internal error: ") + e.what() + "\n"};
  }
}

// Synthesizes, certifies and writes the outputs of one spec (all or nothing) into `result`; the
// exit code of `synth`. The controller files are written under temporary names on a second
// thread while the certificate runs; they go in place with the reports only if it passes (a
// controller the checker rejects is not handed out: only the reports, which say why).
using Synthesis = std::function<synth::SynthesisResult(const synth::Spec&, const synth::SynthesisOptions&)>;
using Certification = std::function<void(const synth::Spec&, synth::SynthesisResult&, const synth::StepProgress&)>;

int SynthesizeAndWrite(const synth::Spec& spec, synth::SynthesisOptions options, const std::string& out_dir,
                       std::ostream& status, synth::SynthesisResult& result, const Synthesis& synthesize = SynthesizeSpec,
                       const Certification& certify_table = CertifySpec) {
  const bool certify = options.certify;
  options.certify = false;
  result = synthesize(spec, options);
  qsc::runtime::AtomicOutputs outputs(out_dir);
  std::future<void> staged = std::async(std::launch::async, [&] { outputs.Stage(synth::ControllerFiles(result)); });
  if (certify) {
    if (options.phase) options.phase("certificate");
    certify_table(spec, result, options.step_progress);
  }
  std::exception_ptr staging_failed;
  try {
    staged.get();
  } catch (...) {
    staging_failed = std::current_exception();
  }
  const bool rejected = !synth::ControllerMayBeWritten(result);
  if (rejected) {  // the staged controller files are dropped either way
    qsc::runtime::WriteFilesAtomically(out_dir, synth::ReportFiles(spec, result));
  } else {
    if (staging_failed) std::rethrow_exception(staging_failed);
    outputs.Stage(synth::ReportFiles(spec, result));
    outputs.Commit();
  }
  if (options.phase) options.phase("");  // the result follows: no progress line any more
  status << synth::Verdict(result) << "\n";
  if (const auto note = synth::JOutsideKNote(spec)) status << "note: " << *note << "\n";
  if (rejected && result.certificate.undecided) {
    std::cerr << "qsc-synth: the controller files are not written, since the table is not certified "
                 "(--no-certify writes them uncertified)\n";
    return kUndecided;
  }
  if (rejected) {
    std::cerr << "qsc-synth: internal error: the synthesized controller failed its certificate; "
                 "controller.json not written\n";
    return kInternal;
  }
  return result.table_covers_j ? kOk : kNotSatisfied;
}

// Shows the synthesis's phases on `progress` (if it draws), each name after `prefix`.
void ShowPhases(qsc::runtime::ProgressLine& progress, const std::string& prefix, synth::SynthesisOptions& options) {
  if (!progress.active()) return;
  options.phase = [&progress, prefix](const std::string& name) {
    if (name.empty())
      progress.Finish();
    else
      progress.Phase(prefix + name, name == "abstraction" ? "cells" : "");
  };
  options.abstraction.progress = [&progress](std::uint64_t done, std::uint64_t total) { progress.Update(done, total); };
  options.step_progress = [&progress](std::string_view step, std::string_view unit, std::uint64_t done,
                                      std::uint64_t total) { progress.Update(step, unit, done, total); };
}

int RunSynth(const std::string& spec_path, const std::string& out_dir, synth::SynthesisOptions options) {
  const synth::Spec spec = synth::ReadSpec(spec_path, options.memory);
  qsc::runtime::ProgressLine progress;
  ShowPhases(progress, "", options);
  synth::SynthesisResult result;
  return SynthesizeAndWrite(spec, options, out_dir, std::cout, result);
}

#ifdef QSC_HAVE_MPI
// The cores this rank may use: those it is bound to (mpirun binds each rank to a core or a socket
// by default), or, unbound, its share of the node's.
unsigned CoresPerRank(unsigned ranks_on_node) {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  const unsigned node = std::max(1u, std::thread::hardware_concurrency());
  if (::sched_getaffinity(0, sizeof allowed, &allowed) != 0) return std::max(1u, node / ranks_on_node);
  const auto bound = static_cast<unsigned>(CPU_COUNT(&allowed));
  return std::max(1u, bound < node ? bound : node / ranks_on_node);
}

// FNV-1a of a file's bytes (of nothing when it cannot be read).
std::uint64_t FileFingerprint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::uint64_t hash = 0xcbf29ce484222325ull;
  for (char c; in.get(c);) hash = (hash ^ static_cast<unsigned char>(c)) * 0x100000001b3ull;
  return hash;
}

// Throws UnreadableInput on every rank unless every rank reads the same spec file (every rank
// calls it together): ranks on other nodes may see other files under the same name.
void CheckSameSpecOnEveryRank(const std::string& spec_path, synth::RankExchange& world) {
  const std::vector<std::uint64_t> all = synth::GatherOnRankZero({FileFingerprint(spec_path)}, world);
  const bool differ = std::any_of(all.begin(), all.end(), [&](std::uint64_t h) { return h != all.front(); });
  if (world.Sum(differ) != 0)
    throw synth::UnreadableInput("the ranks read different files at " + spec_path + " (every rank must read the same spec)");
}

// `synth` on every rank of an MPI launch: each reads the spec, rank 0 takes the output directory,
// and they agree on both before any of them waits for the others; then every rank builds and
// solves its slab and checks its part of the certificate, and rank 0 writes. A rank failing
// later ends them all.
int RunSynthOnRanks(const std::string& spec_path, const std::string& out_dir, synth::SynthesisOptions options,
                    synth::RankExchange& world) {
  const bool root = world.rank() == 0;
  const std::string rank_name = "rank " + std::to_string(world.rank()) + " of " + std::to_string(world.ranks());
  std::optional<synth::Spec> spec;
  std::optional<qsc::runtime::OutputDirectoryLock> output;
  std::optional<Failure> failure;
  try {
    CheckSameSpecOnEveryRank(spec_path, world);
    spec = synth::ReadSpec(spec_path, options.memory);
    CheckMethod(*spec, options);
    if (root) output.emplace(out_dir, SayWaiting);
  } catch (...) {
    failure = FailureOf(std::current_exception(), spec_path);
  }
  const bool root_failed = world.Sum(root && failure) != 0;
  if (world.Sum(failure.has_value()) != 0) {
    // The same error on every rank is said once; one of some ranks only, by each.
    if (failure && (root || !root_failed)) std::cerr << (root ? "" : rank_name + ": ") << failure->message;
    return failure ? failure->code : kOk;
  }
  // Ranks sharing a node share its memory and cores: each gets its part of the default budget and
  // of the threads.
  const unsigned neighbours = synth::RanksOnThisNode();
  if (options.abstraction.memory_budget == 0) options.abstraction.memory_budget = synth::DefaultMemoryBudget() / neighbours;
  if (options.abstraction.threads == 0) options.abstraction.threads = CoresPerRank(neighbours);
  std::optional<qsc::runtime::ProgressLine> progress;
  if (root) ShowPhases(progress.emplace(), "", options);
  std::vector<synth::RankFigures> figures;
  // Rank 0 alone from when the table is gathered (the others are done, or wait in the
  // certificate until `certifying` ends).
  bool gathered = false, certifying = false;
  try {
    if (!root) {
      synth::DistributedSynthesize(*spec, options, world);
      if (!options.certify) return kOk;
      if (const unsigned memory = options.memory.value_or(spec->memory); memory > 1)
        synth::DistributedCertifyMemory(*spec, nullptr, memory, world);
      else
        synth::DistributedCertify(*spec, nullptr, world);
      return kOk;
    }
    synth::SynthesisResult result;
    const int code = SynthesizeAndWrite(
        *spec, options, out_dir, std::cout, result,
        [&](const synth::Spec& s, const synth::SynthesisOptions& o) {
          synth::SynthesisResult r = synth::DistributedSynthesize(s, o, world, &figures);
          gathered = true;
          certifying = options.certify;
          return r;
        },
        [&](const synth::Spec& s, synth::SynthesisResult& r, const synth::StepProgress& p) {
          synth::CertifyTable(s, r, p, &world);
          certifying = false;
        });
    const std::string unit = result.memory > 1 ? " nodes" : " cells";
    for (std::size_t r = 0; r < figures.size(); ++r)
      std::cout << "rank " << r << ": " << figures[r].owned_cells << unit << " owned, " << figures[r].extended_cells
                << " with its halo; " << figures[r].exchanged.exchanges << " exchanges, "
                << figures[r].exchanged.cells_sent << unit << " sent; peak " << figures[r].peak_rss_bytes / (1 << 20)
                << " MB before the table is built\n";
    return code;
  } catch (const synth::BudgetExceeded&) {
    if (gathered && certifying) {
      std::cerr << rank_name << ": " << FailureOf(std::current_exception(), spec_path).message;
      synth::AbortAllRanks(kInvalidInput);
    }
    if (gathered) throw;
    // Every rank refuses together (DistributedSynthesize): rank 0 says why.
    const Failure refusal = FailureOf(std::current_exception(), spec_path);
    if (root) std::cerr << refusal.message;
    return refusal.code;
  } catch (...) {
    if (gathered && !certifying) throw;  // the other ranks are done: rank 0 fails as a single process does
    const Failure failed = FailureOf(std::current_exception(), spec_path);
    std::cerr << rank_name << ": " << failed.message;
    synth::AbortAllRanks(failed.code);
  }
}
#endif

// The subdirectory of a spec's outputs: its name (else its file stem) as one harmless path
// component, suffixed "-2", "-3", ... if an earlier spec of the run took it.
std::string BenchDirectory(const std::string& name, const std::set<std::string>& taken) {
  std::string base = name;
  for (char& c : base)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') c = '_';
  if (!base.empty() && base[0] == '.') base[0] = '_';  // neither hidden nor "." or ".."
  if (base.empty()) base = "spec";
  std::string dir = base;
  for (int k = 2; taken.count(dir) != 0; ++k) dir = base + "-" + std::to_string(k);
  return dir;
}

// One benchmark row per spec, each run end to end (read, synthesize, certify, write) in a child
// process, so that its peak resident memory is its own (wait4's ru_maxrss). The child sends its
// subdirectory's name on a first line, then its row.
int RunBench(const std::vector<std::string>& spec_paths, const std::string& out_dir,
             const synth::SynthesisOptions& options) {
  std::cout << "| problem | cells | inputs | transitions | out pairs | storage | abstraction s | fixed points s | "
               "controller s | certificate s | total s | peak RSS MB | threads | basin | status |\n"
               "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
            << std::flush;
  int worst = kOk;
  std::set<std::string> taken;
  for (const std::string& path : spec_paths) {
    int pipe_ends[2];
    if (::pipe(pipe_ends) != 0) throw std::runtime_error("pipe failed");
    const auto start = std::chrono::steady_clock::now();
    const pid_t child = ::fork();
    if (child < 0) throw std::runtime_error("fork failed");
    if (child == 0) {
      qsc::runtime::StopCleanlyOnSignals("qsc-synth");  // the watcher thread did not fork with it
      ::close(pipe_ends[0]);
      int code = kInternal;
      std::string dir;
      std::ostringstream row;
      try {
        const synth::Spec spec = synth::ReadSpec(path);
        const std::string name = spec.name.empty() ? std::filesystem::path(path).stem().string() : spec.name;
        dir = BenchDirectory(name, taken);
        const std::filesystem::path spec_dir = std::filesystem::path(out_dir) / dir;
        const qsc::runtime::OutputDirectoryLock lock(spec_dir, SayWaiting);
        std::ostringstream ignored;
        qsc::runtime::ProgressLine progress;  // the child's phases, after the spec's place in the run
        synth::SynthesisOptions shown = options;
        ShowPhases(progress, "spec " + std::to_string(&path - spec_paths.data() + 1) + "/" +
                                 std::to_string(spec_paths.size()) + " " + name + ": ", shown);
        synth::SynthesisResult r;
        code = SynthesizeAndWrite(spec, shown, spec_dir.string(), ignored, r);
        const synth::AbstractionSummary& a = r.abstraction_summary;
        row << std::fixed << std::setprecision(2) << name << (dir == name ? "" : " (outputs in " + dir + "/)")
            << " | " << a.cells << " | " << a.inputs << " | " << a.transitions << " | " << a.out_pairs << " | "
            << (a.patterned ? "patterns" : "explicit") << " | " << r.abstraction_seconds << " | "
            << r.fixpoint_seconds << " | " << r.controller_seconds << " | " << r.certify_seconds << " | ";
        std::ostringstream tail;
        tail << a.threads << " | " << (r.memory > 1 ? r.memory_summary.basin_nodes : r.table.size()) << " | " << synth::Status(r);
        row << "\t" << tail.str();
      } catch (const synth::SpecError& e) {
        row << path << " | invalid spec: " << e.what();
        code = kInvalidInput;
      } catch (const synth::UnreadableInput& e) {
        row << path << " | " << e.what();
        code = kUnreadable;
      } catch (const qsc::runtime::OutputError& e) {
        row << path << " | " << e.what();
        code = kCannotWrite;
      } catch (const std::exception& e) {
        row << path << " | failed: " << e.what();
      }
      const std::string text = dir + "\n" + row.str();
      (void)!::write(pipe_ends[1], text.data(), text.size());
      ::_exit(code);
    }
    qsc::runtime::StopWithMe(child);
    ::close(pipe_ends[1]);
    std::string text;
    char buffer[4096];
    for (ssize_t got; (got = ::read(pipe_ends[0], buffer, sizeof buffer)) > 0;) text.append(buffer, static_cast<std::size_t>(got));
    ::close(pipe_ends[0]);
    int status = 0;
    struct rusage usage {};
    ::wait4(child, &status, 0, &usage);
    qsc::runtime::ForgetChild(child);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : kInternal;
    if (const std::size_t end = text.find('\n'); end != std::string::npos) {
      if (end > 0) taken.insert(text.substr(0, end));
      text.erase(0, end + 1);
    }
    const std::size_t tab = text.find('\t');
    std::ostringstream line;
    line << std::fixed << std::setprecision(2) << "| " << text.substr(0, tab);
    if (tab != std::string::npos)
      line << seconds << " | " << std::setprecision(0) << static_cast<double>(usage.ru_maxrss) / 1024.0 << " | "
           << text.substr(tab + 1);
    std::cout << line.str() << " |\n" << std::flush;
    if (code != kOk && code != kNotSatisfied) worst = code;
  }
  return worst;
}

int RunSweep(const std::string& spec_path, const std::string& h_range, const std::string& j_range,
             const std::vector<unsigned>& memories, const std::string& out_dir,
             const synth::AbstractionOptions& options) {
  const synth::Spec spec = synth::ReadSpec(spec_path);
  std::vector<synth::Rational> h_values, j_values;
  try {
    h_values = synth::ParseRange(h_range);
    if (!j_range.empty()) j_values = synth::ParseRange(j_range);
  } catch (const std::invalid_argument& e) {
    std::cerr << "qsc-synth sweep: " << e.what() << "\n";
    return kUsage;
  }
  synth::SweepResult result;
  qsc::runtime::ProgressLine progress;
  synth::AbstractionOptions abstraction = options;
  std::string phase;
  auto show = [&](const std::string& name, std::uint64_t done, std::uint64_t total) {
    if (name != phase) progress.Phase(phase = name, name == "abstraction" ? "cells" : "H values");
    progress.Update(done, total);
  };
  if (progress.active()) {
    progress.Phase(phase = "abstraction", "cells");
    abstraction.progress = [&](std::uint64_t done, std::uint64_t total) { show("abstraction", done, total); };
  }
  try {
    result = synth::Sweep(spec, h_values, j_values, abstraction, memories, progress.active() ? synth::SweepProgress(show) : nullptr);
    progress.Finish();
  } catch (const std::invalid_argument& e) {
    progress.Finish();
    std::cerr << "qsc-synth sweep: " << e.what() << "\n";
    return kUsage;
  }
  qsc::runtime::WriteFilesAtomically(out_dir, {{"sweep.json", synth::SweepJson(spec, result)},
                                        {"sweep.svg", synth::SweepSvg(spec, result)}});
  // Columns as wide as their longest entry, numbers right-aligned.
  std::vector<std::vector<std::string>> table{{"h", "H cells", "invariant", "basin", "J covered", "largest J"}};
  for (const synth::SweepRow& r : result.rows)
    table.push_back({Text(r.h), std::to_string(r.h_cells),
                     std::to_string(r.invariant_cells) + (r.h_invariant ? " (all)" : ""), std::to_string(r.basin_cells),
                     r.realizable ? "yes" : "no", r.largest_j ? Text(*r.largest_j) : std::string("-")});
  std::vector<std::size_t> width(table.front().size(), 0);
  for (const auto& row : table)
    for (std::size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  for (const auto& row : table) {
    std::string line;
    for (std::size_t c = 0; c < row.size(); ++c)
      line += (c ? "  " : "") + std::string(width[c] - row[c].size(), ' ') + row[c];
    std::cout << line << "\n";
  }
  std::cout << "smallest realizable H_h (spec's J): "
            << (result.smallest_realizable_h ? Text(*result.smallest_realizable_h) : std::string("none in range"))
            << "; smallest controlled-invariant H_h: "
            << (result.smallest_invariant_h ? Text(*result.smallest_invariant_h) : std::string("none in range"))
            << "; theory h* = " << (result.theory.h_star ? Text(*result.theory.h_star) : std::string("n/a")) << "\n";
  for (const synth::MemorySweep& m : result.memories)
    std::cout << "memory " << m.memory << " (" << m.nodes << " nodes): smallest realizable H_h (spec's J): "
              << (m.smallest_realizable_h ? Text(*m.smallest_realizable_h) : std::string("none in range")) << "\n";
  return kOk;
}

// `certify`; `certify_table` checks the table (Certify or CertifyMemory; on ranks their distributed forms).
using AnyTable = std::variant<qsc::runtime::ControllerTable, qsc::runtime::MemoryTable>;
using TableCertification = std::function<synth::Certificate(const synth::Spec&, const AnyTable&)>;

synth::Certificate CertifyAnyTable(const synth::Spec& spec, const AnyTable& table) {
  if (const auto* m = std::get_if<qsc::runtime::MemoryTable>(&table)) return synth::CertifyMemory(spec, *m, m->memory);
  return synth::Certify(spec, std::get<qsc::runtime::ControllerTable>(table));
}

// The spec read at a table's memory: a memory-L table is checked at memory L whatever the spec's
// synthesis.memory says (an H without a complete cell is then no error); a memoryless one at the
// spec's own.
synth::Spec ReadSpecForTable(const std::string& spec_path, unsigned table_memory) {
  return synth::ReadSpec(spec_path, table_memory > 1 ? std::optional<unsigned>(table_memory) : std::nullopt);
}

int RunCertify(const std::string& spec_path, const std::string& controller_path,
               const TableCertification& certify_table = CertifyAnyTable) {
  // The table is read first for its memory; a spec error is still reported before a table error.
  std::optional<AnyTable> table;
  std::exception_ptr table_error;
  try {
    table = qsc::runtime::ReadAnyController(controller_path);
  } catch (const qsc::runtime::TableError&) {
    table_error = std::current_exception();
  }
  const auto* memory_table = table ? std::get_if<qsc::runtime::MemoryTable>(&*table) : nullptr;
  const bool memory = memory_table != nullptr;
  const synth::Spec spec = ReadSpecForTable(spec_path, memory ? memory_table->memory : 1);
  if (table && spec.stated_memory != spec.memory)
    std::cout << "note: the table has memory " << spec.memory << " and the spec's synthesis.memory is "
              << spec.stated_memory << ": checked at the table's memory " << spec.memory << "\n";
  else if (table && !memory && spec.stated_memory > 1)
    std::cout << "note: the table is memoryless and the spec's synthesis.memory is " << spec.stated_memory
              << ": checked as a memoryless controller\n";
  synth::Certificate certificate;
  try {
    if (table_error) std::rethrow_exception(table_error);
    certificate = certify_table(spec, *table);
  } catch (const qsc::runtime::TableUnreadable& e) {
    std::cerr << "qsc-synth: " << e.what() << "\n";
    return kUnreadable;
  } catch (const qsc::runtime::TableError& e) {
    std::cerr << "qsc-synth: invalid controller " << controller_path << ": " << e.what() << "\n";
    return kInvalidInput;
  }
  if (certificate.undecided) {
    std::cout << "certificate " << certificate.failure << "\n";
    return kUndecided;
  }
  if (!certificate.ok) {
    std::cout << "certificate FAILED: " << certificate.failure << "\n";
    return kNotSatisfied;
  }
  const std::string unit = memory ? " nodes" : " entries";
  std::cout << "certificate ok: the table is sound on its " << certificate.entries << unit << " ("
            << certificate.transitions << " closed-loop transitions, "
            << (memory ? std::string() : std::to_string(certificate.projected_decisions) +
                                             " offsets decided by the projected condition and ")
            << certificate.linear_programs << " decided by LPs"
            << (certificate.linear_programs == 0
                    ? std::string()
                    : " (" + std::to_string(certificate.guided_programs) + " of them from a floating-point answer checked exactly)")
            << ", max steps "
            << (certificate.max_steps ? std::to_string(*certificate.max_steps) : std::string("-")) << ", "
            << certificate.unbounded_entries << unit << " without a step bound); ";
  if (!certificate.j_covered) {
    std::cout << "but it does not solve the spec: " << certificate.j_cells_uncovered << " of " << certificate.j_cells
              << " J cells have no entry (" << certificate.failure << ")\n";
    if (const auto note = synth::JOutsideKNote(spec)) std::cout << "note: " << *note << "\n";
    return kNotSatisfied;
  }
  std::cout << "all " << certificate.j_cells << " J cells covered\n";
  return kOk;
}

#ifdef QSC_HAVE_MPI
// `certify` on every rank of an MPI launch: rank 0 reads the spec and the table as one process
// does; the table is then checked by all ranks (DistributedCertify, DistributedCertifyMemory),
// which wait for rank 0 to tell them whether and which (a failure before ends them at once).
int RunCertifyOnRanks(const std::string& spec_path, const std::string& controller_path, synth::RankExchange& world) {
  const std::string rank_name = "rank " + std::to_string(world.rank()) + " of " + std::to_string(world.ranks());
  bool told = false, certifying = false;  // rank 0: the others know whether to join; they wait in it
  try {
    if (world.rank() != 0) {
      // 0: nothing to check; 1: a memoryless table; 1 + L: a memory table of memory L.
      const std::uint64_t told_kind = world.Sum(0);
      if (told_kind == 0) return kOk;
      try {
        CheckSameSpecOnEveryRank(spec_path, world);
      } catch (const synth::UnreadableInput&) {
        return kUnreadable;  // rank 0 says why
      }
      const synth::Spec spec = ReadSpecForTable(spec_path, static_cast<unsigned>(told_kind - 1));
      if (told_kind == 1)
        synth::DistributedCertify(spec, nullptr, world);
      else
        synth::DistributedCertifyMemory(spec, nullptr, static_cast<unsigned>(told_kind - 1), world);
      return kOk;
    }
    const int code = RunCertify(spec_path, controller_path, [&](const synth::Spec& spec, const AnyTable& table) {
      const auto* m = std::get_if<qsc::runtime::MemoryTable>(&table);
      world.Sum(m ? 1 + std::uint64_t{m->memory} : 1);
      told = true;
      CheckSameSpecOnEveryRank(spec_path, world);
      certifying = true;
      synth::Certificate certificate =
          m ? synth::DistributedCertifyMemory(spec, m, m->memory, world)
            : synth::DistributedCertify(spec, &std::get<qsc::runtime::ControllerTable>(table), world);
      certifying = false;
      return certificate;
    });
    if (!told) world.Sum(0);
    return code;
  } catch (...) {
    if (world.rank() == 0 && !certifying) {
      if (!told) world.Sum(0);  // the others end; rank 0 fails as one process does
      throw;
    }
    const Failure failed = FailureOf(std::current_exception(), spec_path);
    std::cerr << rank_name << ": " << failed.message;
    synth::AbortAllRanks(failed.code);
  }
}
#endif

// glibc reads its tunables only at start-up: re-execute once with them set (on failure, carry on).
// - The engine's arrays (hundreds of MB) fault in page by page, and on virtual machines every
//   fault is costly: glibc backs its large chunks with transparent huge pages when asked to.
// - Every thread shares one malloc arena (see main), and the memory certificate's threads
//   allocate GMP numbers all the time: a per-thread cache of 1000 freed chunks per size (7 by
//   default) serves them without the arena's lock (dc_motor at memory 2: 12.9 s on two threads
//   with the default, 6.0 s with it, 8.5 s on one thread).
void TuneMalloc(char** argv) {
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  std::string value = tunables ? tunables : "";
  bool added = false;
  for (const char* wanted : {"glibc.malloc.hugetlb=1", "glibc.malloc.tcache_count=1000"}) {
    const std::string name = std::string(wanted).substr(0, std::string(wanted).find('='));
    if (value.find(name) != std::string::npos) continue;
    value += (value.empty() ? "" : ":") + std::string(wanted);
    added = true;
  }
  if (added && ::setenv("GLIBC_TUNABLES", value.c_str(), 1) == 0) ::execv("/proc/self/exe", argv);
}

// GMP grows its numbers with realloc, which glibc serves under the arena's lock and never from
// the per-thread caches: a fresh chunk and a copy are served from them.
void* ReallocateFromCache(void* old, std::size_t old_size, std::size_t new_size) {
  void* fresh = std::malloc(new_size);
  if (fresh == nullptr) {  // as GMP's own allocator does
    std::fputs("GNU MP: Cannot reallocate memory\n", stderr);
    std::abort();
  }
  std::memcpy(fresh, old, std::min(old_size, new_size));
  std::free(old);
  return fresh;
}

}  // namespace

int main(int argc, char** argv) {
  TuneMalloc(argv);
  // Memory freed by one phase is reused by the next instead of being returned and faulted in
  // again (zeroed by the kernel: a tenth of the run on P2): one malloc arena for every thread
  // (with the per-thread caches of TuneMalloc they hardly contend), and arrays up to glibc's
  // largest threshold, 32 MiB, from the heap rather than from mmap.
  ::mallopt(M_ARENA_MAX, 1);
  ::mp_set_memory_functions(nullptr, ReallocateFromCache, nullptr);
  ::mallopt(M_MMAP_THRESHOLD, 32 << 20);
#ifdef QSC_HAVE_MPI
  // Under an MPI launcher `synth` runs on every rank; the other commands on rank 0 alone.
  std::optional<synth::MpiSession> mpi;
  std::unique_ptr<synth::RankExchange> world;
  if (synth::LaunchedByMpiLauncher()) {
    // MPI starts threads of its own: they must inherit SIGINT and SIGTERM blocked, for the stop
    // watcher of StopCleanlyOnSignals to receive them (see interruption.hpp).
    sigset_t stops;
    sigemptyset(&stops);
    sigaddset(&stops, SIGINT);
    sigaddset(&stops, SIGTERM);
    ::pthread_sigmask(SIG_BLOCK, &stops, nullptr);
    mpi.emplace(argc, argv);
    world = synth::WorldExchange();
    if (world->rank() != 0) std::cout.rdbuf(nullptr);
  }
#endif
  CLI::App app{"qsc-synth: exact symbolic controller synthesis under assigned I/O quantization", "qsc-synth"};
  app.option_defaults()->always_capture_default();  // --help shows every default
  app.require_subcommand(1);
#ifdef QSC_HAVE_MPI
  const std::string ranks = "MPI ranks: yes";
#else
  const std::string ranks = "MPI ranks: no";
#endif
  qsc::runtime::AddVersionFlag(app, QSC_VERSION,
                               "build " + std::string(QSC_BUILD_TYPE) + ", " + ranks + ", exact arithmetic: GMP " + gmp_version);
  std::string spec_path, out_dir, controller_path;
  unsigned threads = 0;
  bool no_certify = false;

  CLI::App* check = app.add_subcommand("check", "Validate a spec and print its sizes");
  check->add_option("SPEC", spec_path, "Spec file (qsc: 1)")->required();

  CLI::App* synth_cmd = app.add_subcommand("synth", "Synthesize and certify a controller");
  synth_cmd->add_option("SPEC", spec_path, "Spec file (qsc: 1)")->required();
  synth_cmd->add_option("-o,--output", out_dir, "Output directory")->required();
  synth_cmd->add_option("--threads", threads, "Threads for the abstraction (0: all cores)");
  unsigned memory = 0;
  synth_cmd->add_option("--memory", memory, "Output words of this many cells (0: the spec's synthesis.memory, default 1)")
      ->check(CLI::Range(0u, synth::kMaxMemory));
  synth_cmd->add_flag("--no-certify", no_certify, "Skip the independent certificate");

  std::string method_name = "maximal";
  synth_cmd->add_option("--method", method_name,
                        "maximal: the engine's controller on the maximal basin; rounding: the explicit "
                        "rounding controller of the theory, judged and certified the same way")
      ->check(CLI::IsMember({"maximal", "rounding"}));
  std::string storage_name = "auto";
  synth_cmd->add_option("--storage", storage_name,
                        "auto: translated successor patterns where they apply, else explicit lists; "
                        "explicit: store every transition (the exact-only reference path)")
      ->check(CLI::IsMember({"auto", "explicit"}));

  CLI::App* analyze = app.add_subcommand("analyze", "Closed-form theory: canonical form, bounds, dead-beat gain");
  analyze->add_option("SPEC", spec_path, "Spec file (qsc: 1)")->required();
  bool exact = false;
  analyze->add_flag("--exact", exact, "Print the exact fraction beside each decimal that is not the number itself");

  std::string h_range, j_range;
  CLI::App* sweep = app.add_subcommand("sweep", "Re-solve one abstraction for a range of hypercubes H_h (and J_j)");
  sweep->add_option("SPEC", spec_path, "Spec file (qsc: 1)")->required();
  sweep->add_option("--h", h_range, "H half-widths FROM:TO:STEP")->required();
  sweep->add_option("--j", j_range, "J half-widths FROM:TO:STEP (default: multiples of the output step)");
  sweep->add_option("-o,--output", out_dir, "Output directory (sweep.json, sweep.svg)")->required();
  sweep->add_option("--threads", threads, "Threads for the abstraction (0: all cores)");
  std::vector<unsigned> sweep_memories;
  sweep->add_option("--memory", sweep_memories,
                    "Memories L, e.g. 1,2,3: per L the smallest h with the spec (its J) realizable at H = H_h")
      ->delimiter(',')
      ->check(CLI::Range(1u, synth::kMaxMemory));

  std::vector<std::string> bench_specs;
  CLI::App* bench = app.add_subcommand("bench", "Benchmark: synthesize, certify and write each spec in its own "
                                                "process; print a table with timings and peak memory");
  bench->add_option("SPEC", bench_specs, "Spec files")->required()->default_str("");  // not "[]"
  bench->add_option("-o,--output", out_dir, "Directory for the outputs (one subdirectory per spec)")->required();
  bench->add_option("--threads", threads, "Threads (0: all cores)");
  bench->add_option("--storage", storage_name, "auto or explicit, as for synth")
      ->check(CLI::IsMember({"auto", "explicit"}));
  bench->add_flag("--no-certify", no_certify, "Skip the independent certificate");

  CLI::App* certify = app.add_subcommand("certify", "Check a controller table against a spec");
  certify->add_option("SPEC", spec_path, "Spec file (qsc: 1)")->required();
  certify->add_option("CONTROLLER", controller_path, "controller.json or controller.qsct")->required();

  double timeout = 0;
  for (CLI::App* command : {synth_cmd, sweep, bench, certify})
    command->add_option("--timeout", timeout, "Stop after this many seconds, writing nothing (exit 124; 0: no limit)")
        ->check(CLI::NonNegativeNumber);
  std::string max_memory;
  const CLI::Validator byte_count(
      [](std::string& text) {
        try {
          synth::ParseByteCount(text);
          return std::string();
        } catch (const std::invalid_argument& e) {
          return std::string(e.what());
        }
      },
      "SIZE");
  for (CLI::App* command : {synth_cmd, sweep, bench})
    command->add_option("--max-memory", max_memory,
                        "Refuse (exit 65) a synthesis estimated to need more, e.g. 8G, 512M (default: 75 % of physical memory)")
        ->check(byte_count);

  if (const auto code = qsc::runtime::ParseCommandLine(app, argc, argv)) return *code;
#ifdef QSC_HAVE_MPI
  if (world && world->rank() != 0) {
    // The other ranks write nothing: a signal ends them as it would any process (quietly, also
    // when mpirun ends them after rank 0 has exited with a code other than 0).
    sigset_t stops;
    sigemptyset(&stops);
    sigaddset(&stops, SIGINT);
    sigaddset(&stops, SIGTERM);
    ::pthread_sigmask(SIG_UNBLOCK, &stops, nullptr);
  } else
#endif
    qsc::runtime::StopCleanlyOnSignals("qsc-synth", timeout > 0 ? std::optional(timeout) : std::nullopt);

  try {
#ifdef QSC_HAVE_MPI
    if (world && !synth_cmd->parsed() && !certify->parsed() && world->rank() != 0) return kOk;
#endif
    if (check->parsed()) return RunCheck(spec_path);
    // The output directory is checked and taken before any work, until the outputs are in place.
    std::optional<qsc::runtime::OutputDirectoryLock> output;
#ifdef QSC_HAVE_MPI
    const bool on_ranks = world != nullptr;
#else
    const bool on_ranks = false;
#endif
    if ((synth_cmd->parsed() && !on_ranks) || sweep->parsed() || bench->parsed()) output.emplace(out_dir, SayWaiting);
    synth::SynthesisOptions options;
    options.method = method_name == "rounding" ? synth::Method::kRounding : synth::Method::kMaximal;
    if (memory > 0) options.memory = memory;
    options.abstraction.threads = threads;
    if (!max_memory.empty()) options.abstraction.memory_budget = synth::ParseByteCount(max_memory);
    options.abstraction.storage = storage_name == "explicit" ? synth::Storage::kExplicit : synth::Storage::kAuto;
    options.certify = !no_certify;
    options.keep_engine_arrays = false;  // the commands only need the table and the summaries
#ifdef QSC_HAVE_MPI
    if (synth_cmd->parsed() && world) return RunSynthOnRanks(spec_path, out_dir, std::move(options), *world);
#endif
    if (synth_cmd->parsed()) return RunSynth(spec_path, out_dir, std::move(options));
    if (bench->parsed()) return RunBench(bench_specs, out_dir, options);
    if (analyze->parsed()) return RunAnalyze(spec_path, exact);
    if (sweep->parsed()) return RunSweep(spec_path, h_range, j_range, sweep_memories, out_dir, options.abstraction);
#ifdef QSC_HAVE_MPI
    if (certify->parsed() && world) return RunCertifyOnRanks(spec_path, controller_path, *world);
#endif
    if (certify->parsed()) return RunCertify(spec_path, controller_path);
  } catch (...) {
    const Failure failure = FailureOf(std::current_exception(), spec_path);
    std::cerr << failure.message;
    return failure.code;
  }
  return kUsage;
}
