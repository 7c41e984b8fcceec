#include "qsc/synth/report.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <fstream>

#include <nlohmann/json.hpp>

namespace qsc::synth {

std::string Status(const SynthesisResult& result) { return result.realizable ? "realizable" : "unrealizable"; }

namespace {

using nlohmann::ordered_json;

struct BasinSummary {
  std::uint64_t cells = 0, unbounded = 0;
  std::uint32_t max_steps = 0;
};

BasinSummary Summarize(const CellSet& basin, const ControllerChoice& choice) {
  BasinSummary s;
  for (std::size_t c = 0; c < basin.size(); ++c) {
    if (!basin[c]) continue;
    ++s.cells;
    if (choice.steps[c] == kUnreached) {
      ++s.unbounded;
    } else {
      s.max_steps = std::max(s.max_steps, choice.steps[c]);
    }
  }
  return s;
}

ordered_json Exact(const Rational& x) { return ordered_json{{"value", ToDouble(x)}, {"exact", ToString(x)}}; }

ordered_json ExactVector(const RationalVector& v) {
  ordered_json values = ordered_json::array(), exact = ordered_json::array();
  for (const Rational& x : v) {
    values.push_back(ToDouble(x));
    exact.push_back(ToString(x));
  }
  return ordered_json{{"value", values}, {"exact", exact}};
}

template <class T>
ordered_json Optional(const std::optional<T>& x) {
  return x ? Exact(*x) : ordered_json(nullptr);
}

}  // namespace

std::string TheoryJson(const Theory& t) {
  ordered_json j;
  j["single_input"] = t.single_input;
  j["characteristic_polynomial_a"] = ExactVector(t.a);
  j["S"] = Exact(t.S);
  j["abs_det_A"] = Exact(t.abs_det);
  ordered_json eigen = ordered_json::array();
  for (const auto& e : t.eigenvalues) eigen.push_back({{"re", e.real()}, {"im", e.imag()}});
  j["eigenvalues"] = eigen;
  if (t.single_input) {
    j["controllable"] = t.controllable;
    j["canonical_coordinates"] = t.canonical_coordinates;
    if (t.controllable) {
      ordered_json T = ordered_json::array();
      for (const auto& row : t.T) T.push_back(ExactVector(row)["exact"]);
      j["T_exact"] = T;
      j["condition_T"] = t.condition_T;
      j["ill_conditioned"] = t.ill_conditioned;
      j["deadbeat_gain_k"] = ExactVector(t.k);
    }
    if (t.alphabet) {
      j["mu"] = Exact(t.alphabet->mu);
      j["N"] = t.alphabet->N().get_str();
    }
    j["epsilon"] = Optional(t.epsilon);
    j["box_bound"] = t.box_bound.empty() ? ordered_json(nullptr) : ExactVector(t.box_bound);
    j["exact_state_min_half_width"] = Optional(t.exact_state_min_half_width);
    j["h_star"] = Optional(t.h_star);
    j["j_range"] = t.j_min ? ordered_json{{"min", Exact(*t.j_min)}, {"max", Exact(*t.j_max)}} : ordered_json(nullptr);
  }
  j["notes"] = t.notes;
  return j.dump(2);
}

std::string ReportJson(const Spec& spec, const SynthesisResult& result) {
  const Abstraction& a = result.abstraction;
  std::uint64_t invariant = 0;
  for (std::uint8_t f : result.fixpoint.invariant) invariant += f;
  const BasinSummary maximal = Summarize(result.fixpoint.basin, result.choice);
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
  report["basin"] = {{"cells", maximal.cells},
                     {"max_steps", maximal.max_steps},
                     {"unbounded_steps_cells", maximal.unbounded},
                     {"outer_iterations", result.fixpoint.outer_iterations}};
  report["practical_stability"] = {{"holds", result.realizable},
                                   {"J_cells_outside_basin", result.sets.j_cells_outside_basin}};
  ordered_json controller = {{"method", result.method == Method::kRounding ? "rounding" : "maximal"},
                             {"cells", result.table.entries.size()},
                             {"covers_J", result.table_covers_j}};
  if (result.rounding) {
    const BasinSummary r = Summarize(result.rounding->fixpoint.basin, result.rounding->choice);
    controller["max_steps"] = r.max_steps;
    controller["unbounded_steps_cells"] = r.unbounded;
    controller["basin_fraction_of_maximal"] = maximal.cells ? static_cast<double>(r.cells) / maximal.cells : 0.0;
  } else {
    controller["max_steps"] = maximal.max_steps;
    controller["unbounded_steps_cells"] = maximal.unbounded;
  }
  report["controller"] = controller;
  report["theory"] = ordered_json::parse(TheoryJson(result.theory));
  const Certificate& cert = result.certificate;
  ordered_json certificate = {{"checked", result.certificate_checked},
                              {"ok", result.certificate_checked ? ordered_json(cert.ok) : ordered_json(nullptr)},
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

namespace {

// Writes and flushes one file to disk; false on any error.
bool WriteDurably(const std::filesystem::path& path, const std::string& content) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return false;
  std::size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n <= 0) {
      ::close(fd);
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  const bool synced = ::fsync(fd) == 0;
  return ::close(fd) == 0 && synced;
}

}  // namespace

void WriteFilesAtomically(const std::filesystem::path& dir,
                          const std::vector<std::pair<std::string, std::string>>& files) {
  namespace fs = std::filesystem;
  std::error_code error;
  fs::create_directories(dir, error);
  if (error || !fs::is_directory(dir))
    throw OutputError("cannot create output directory " + dir.string() +
                      (error ? ": " + error.message() : std::string()));
  for (const auto& [name, content] : files) {
    const fs::path target = dir / name;
    if (fs::exists(fs::symlink_status(target)) && !fs::is_regular_file(fs::symlink_status(target)))
      throw OutputError("cannot write " + target.string() + ": exists and is not a regular file");
  }
  const std::string suffix = "." + std::to_string(::getpid());
  std::vector<fs::path> temporaries, backups(files.size()), placed;
  auto roll_back = [&] {
    for (const fs::path& p : placed) fs::remove(p, error);
    for (std::size_t i = 0; i < files.size(); ++i)
      if (!backups[i].empty()) fs::rename(backups[i], dir / files[i].first, error);
    for (const fs::path& t : temporaries) fs::remove(t, error);
  };
  for (const auto& [name, content] : files) {
    temporaries.push_back(dir / ("." + name + ".tmp" + suffix));
    if (!WriteDurably(temporaries.back(), content)) {
      roll_back();
      throw OutputError("cannot write " + (dir / name).string());
    }
  }
  // Existing outputs step aside first, so a failure part-way can put every one of them back.
  for (std::size_t i = 0; i < files.size(); ++i) {
    const fs::path target = dir / files[i].first;
    if (!fs::exists(target)) continue;
    const fs::path backup = dir / ("." + files[i].first + ".old" + suffix);
    fs::rename(target, backup, error);
    if (error) {
      roll_back();
      throw OutputError("cannot replace " + target.string() + ": " + error.message());
    }
    backups[i] = backup;
  }
  for (std::size_t i = 0; i < files.size(); ++i) {
    const fs::path target = dir / files[i].first;
    fs::rename(temporaries[i], target, error);
    if (error) {
      roll_back();
      throw OutputError("cannot write " + target.string() + ": " + error.message());
    }
    placed.push_back(target);
  }
  for (const fs::path& b : backups)
    if (!b.empty()) fs::remove(b, error);
  const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
}

}  // namespace qsc::synth
