#pragma once
/// The problem file (`qsc: 1`): a plain value type with exact data, and its validating reader.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "qsc/runtime/simulation/system.hpp"
#include "qsc/runtime/tables/memory_table.hpp"
#include "qsc/synth/model/exact.hpp"
#include "qsc/synth/model/grid.hpp"

namespace qsc::synth {

enum class Objective { kPracticalStability, kInvariance, kReach };

std::string_view ObjectiveName(Objective objective);

struct Spec {
  std::string name;
  RationalMatrix A;  // n x n
  RationalMatrix B;  // n x m
  std::optional<Box> disturbance;
  RationalMatrix inputs;  // the alphabet in order, each of length m
  RationalVector step;    // output quantizer
  RationalVector offset;
  Box K, H, J;
  Objective objective = Objective::kPracticalStability;
  /// Output words of this many cells (synthesis.memory); 1: memoryless, cell → input.
  unsigned memory = 1;
  /// synthesis.memory as the spec states it (1 when absent), before any memory given instead.
  unsigned stated_memory = 1;

  std::size_t n() const { return A.size(); }
  std::size_t m() const { return B.empty() ? 0 : B.front().size(); }
};

/// An invalid spec (exit 65): `json_path` such as `$.system.A[1]`, and what is wrong there.
class SpecError : public std::runtime_error {
 public:
  SpecError(std::string json_path, const std::string& message)
      : std::runtime_error(json_path + ": " + message), json_path_(std::move(json_path)) {}
  const std::string& json_path() const { return json_path_; }

 private:
  std::string json_path_;
};

/// A file that cannot be read at all (exit 66).
class UnreadableInput : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr std::size_t kMaxDimension = 6;
inline constexpr unsigned kMaxMemory = runtime::kMaxMemory;
using runtime::kMaxAlphabet;

/// Parses and validates a spec text; `memory` (synth --memory) replaces synthesis.memory. An H box
/// without a complete cell is an error only at the spec's own memory 1. Throws SpecError.
Spec ParseSpec(std::string_view json_text, std::optional<unsigned> memory = std::nullopt);

/// Reads and validates a spec file (`memory` as for ParseSpec). Throws UnreadableInput or SpecError.
Spec ReadSpec(const std::filesystem::path& path, std::optional<unsigned> memory = std::nullopt);

/// This machine's memory, and a byte count as "1.5 GiB" (size checks and their messages).
std::uint64_t PhysicalMemoryBytes();
std::string GiB(const Integer& bytes);

/// Reads a whole file; throws UnreadableInput.
std::string ReadTextFile(const std::filesystem::path& path);

}  // namespace qsc::synth
