#pragma once
/// The concrete system of a spec in double precision, for simulation: read from the same spec
/// file as the engine, without the engine (no exact arithmetic; the engine validates specs fully).

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace qsc::runtime {

struct BoxD {
  std::vector<double> lower, upper;
  bool Contains(const std::vector<double>& x) const;
};

struct LinearSystem {
  std::string name;
  std::vector<std::vector<double>> A, B;
  std::optional<BoxD> W;
  std::vector<double> step, offset;
  BoxD K, H, J;
  std::size_t n() const { return A.size(); }
  std::size_t m() const { return B.empty() ? 0 : B[0].size(); }
  /// x+ = A x + B u + w
  std::vector<double> Next(const std::vector<double>& x, const std::vector<double>& u,
                           const std::vector<double>& w) const;
};

/// An unusable spec for simulation; the message names the JSON path.
class SystemError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Throws SystemError (the message says when the file cannot be read).
LinearSystem ReadSystem(const std::filesystem::path& path);

}  // namespace qsc::runtime
