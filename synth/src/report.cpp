#include "qsc/synth/report.hpp"

#include <unistd.h>

#include <fstream>

#include <nlohmann/json.hpp>

namespace qsc::synth {

std::string Status(const SynthesisResult& result) {
  if (result.certificate_checked && !result.certificate.ok) return "uncertified";
  return result.realizable ? "realizable" : "unrealizable";
}

std::string ReportJson(const Spec& spec, const SynthesisResult& result) {
  using nlohmann::ordered_json;
  const Abstraction& a = result.abstraction;
  std::uint64_t invariant = 0, basin = 0, unbounded = 0;
  std::uint32_t max_steps = 0;
  for (std::uint32_t c = 0; c < a.cell_count(); ++c) {
    invariant += result.fixpoint.invariant[c];
    if (!result.fixpoint.basin[c]) continue;
    ++basin;
    if (result.choice.steps[c] == kUnreached) {
      ++unbounded;
    } else {
      max_steps = std::max(max_steps, result.choice.steps[c]);
    }
  }
  ordered_json report;
  report["qsc_report"] = 1;
  report["spec"] = spec.name;
  report["status"] = Status(result);
  report["objective"] = ObjectiveName(spec.objective);
  report["abstraction"] = {{"cells", a.cell_count()},
                           {"inputs", a.input_count()},
                           {"transitions", a.transition_count()},
                           {"out_pairs", a.out_pair_count()},
                           {"seconds", result.abstraction_seconds},
                           {"normals", a.normal_count()},
                           {"arithmetic", ArithmeticName(a.arithmetic())},
                           {"exact_fallbacks", 0},
                           {"threads", a.threads()}};
  report["sets"] = {{"K_cells", result.sets.k_cells},
                    {"H_cells", result.sets.h_cells},
                    {"J_cells", result.sets.j_cells},
                    {"J_cells_outside_K", result.sets.j_cells_outside_k}};
  report["invariant"] = {{"cells", invariant}};
  report["basin"] = {{"cells", basin},
                     {"max_steps", max_steps},
                     {"unbounded_steps_cells", unbounded},
                     {"outer_iterations", result.fixpoint.outer_iterations}};
  report["practical_stability"] = {{"holds", result.realizable},
                                   {"J_cells_outside_basin", result.sets.j_cells_outside_basin}};
  const Certificate& cert = result.certificate;
  ordered_json certificate = {{"ok", cert.ok},
                              {"j_covered", cert.j_covered},
                              {"method", "exact LP per distinct cell-to-candidate offset (CGAL QP solver, "
                                         "Gmpz); Boost.Graph strong_components"},
                              {"entries", cert.entries},
                              {"transitions", cert.transitions},
                              {"candidates", cert.candidates},
                              {"linear_programs", cert.linear_programs},
                              {"unbounded_entries", cert.unbounded_entries},
                              {"seconds", cert.seconds}};
  certificate["max_steps"] = cert.max_steps ? ordered_json(*cert.max_steps) : ordered_json(nullptr);
  certificate["failure"] = cert.failure.empty() ? ordered_json(nullptr) : ordered_json(cert.failure);
  report["certificate"] = certificate;
  report["timing"] = {{"abstraction_seconds", result.abstraction_seconds},
                      {"fixpoint_seconds", result.fixpoint_seconds},
                      {"controller_seconds", result.controller_seconds},
                      {"certificate_seconds", result.certify_seconds}};
  return report.dump(2) + "\n";
}

void WriteFilesAtomically(const std::filesystem::path& dir,
                          const std::vector<std::pair<std::string, std::string>>& files) {
  namespace fs = std::filesystem;
  std::error_code error;
  fs::create_directories(dir, error);
  if (error || !fs::is_directory(dir))
    throw OutputError("cannot create output directory " + dir.string() +
                      (error ? ": " + error.message() : std::string()));
  std::vector<fs::path> temporaries;
  auto discard = [&] {
    for (const fs::path& t : temporaries) fs::remove(t, error);
  };
  const std::string suffix = ".tmp." + std::to_string(::getpid());
  for (const auto& [name, content] : files) {
    const fs::path temporary = dir / ("." + name + suffix);
    temporaries.push_back(temporary);
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out << content;
    out.close();
    if (!out) {
      discard();
      throw OutputError("cannot write " + (dir / name).string());
    }
  }
  for (std::size_t i = 0; i < files.size(); ++i) {
    fs::rename(temporaries[i], dir / files[i].first, error);
    if (error) {
      discard();
      throw OutputError("cannot write " + (dir / files[i].first).string() + ": " + error.message());
    }
  }
}

}  // namespace qsc::synth
