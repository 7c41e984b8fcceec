#pragma once
/// The concrete system of a spec for simulation: its exact data (rationals, from the spec's number
/// lexemes) and their nearest doubles, read from the same spec file as the engine, without the
/// engine (the engine validates specs fully).

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "qsc/runtime/base/rational.hpp"

namespace qsc::runtime {

using RationalVector = std::vector<Rational>;
using RationalMatrix = std::vector<RationalVector>;  // row-major

inline constexpr std::size_t kMaxAlphabet = 1u << 16;

struct BoxD {
  std::vector<double> lower, upper;
  bool Contains(const std::vector<double>& x) const;
};

/// A closed box with rational bounds.
struct RationalBox {
  RationalVector lower, upper;
  bool Contains(const RationalVector& x) const;
};

/// The spec's data exactly; the doubles of LinearSystem are their nearest doubles.
struct ExactSystem {
  RationalMatrix A, B;
  std::optional<RationalBox> W;
  RationalMatrix inputs;  // the alphabet, in the engine's order
  RationalVector step, offset;
  RationalBox K, H, J;
};

struct LinearSystem {
  std::string name;
  std::vector<std::vector<double>> A, B;
  std::optional<BoxD> W;
  std::vector<std::vector<double>> inputs;
  std::vector<double> step, offset;
  BoxD K, H, J;
  ExactSystem exact;
  std::size_t n() const { return A.size(); }
  std::size_t m() const { return B.empty() ? 0 : B[0].size(); }
  /// x+ = A x + B u + w
  std::vector<double> Next(const std::vector<double>& x, const std::vector<double>& u,
                           const std::vector<double>& w) const;
};

/// The system of exact data, with the nearest doubles beside them.
LinearSystem FromExact(std::string name, ExactSystem exact);

/// The uniform alphabet: every k⊙step (k integer) with lower <= k⊙step <= upper, the last component
/// varying fastest; empty when a component has no such multiple. Throws std::length_error when it
/// would have more than `max_count` inputs.
RationalMatrix UniformAlphabet(const RationalVector& step, const RationalVector& lower, const RationalVector& upper,
                               std::size_t max_count = kMaxAlphabet);

/// An unusable spec for simulation; the message names the JSON path.
class SystemError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Throws SystemError (the message says when the file cannot be read).
LinearSystem ReadSystem(const std::filesystem::path& path);

}  // namespace qsc::runtime
