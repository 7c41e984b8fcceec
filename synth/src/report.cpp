#include "qsc/synth/report.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <fstream>

#include <nlohmann/json.hpp>

namespace qsc::synth {

std::string Status(const SynthesisResult& result) { return result.realizable ? "realizable" : "unrealizable"; }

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
