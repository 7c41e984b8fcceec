#pragma once
// The memory certificate's checks one by one, for the ranks (distributed_certify_memory.cpp):
// the table's shape, the nodes' own checks over a part of the table, J's coverage.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "qsc/runtime/tables/memory_table.hpp"
#include "qsc/synth/certificate/certify.hpp"
#include "qsc/synth/model/progress.hpp"
#include "table_checks.hpp"

namespace qsc::synth {
namespace certificate {
class MemoryCertifier;
}

class MemoryNodeChecks {
 public:
  // Counts (transitions, candidates, linear programs, J cells) go to `result`.
  MemoryNodeChecks(const Spec& spec, const runtime::MemoryTable& table, unsigned memory, const StepProgress& progress,
                   Certificate& result);
  ~MemoryNodeChecks();

  // The header and memory, every window well formed and unique.
  certificate::Check Shape();
  // After Shape: the nodes before `checked` on their own (their image inside K, their next entries
  // exactly the cells they meet, each at the extended window's node, an input unless a Safe reach
  // node), with their closed-loop edges into `edges`.
  certificate::Check Nodes(std::uint32_t checked, std::vector<std::pair<std::uint32_t, std::uint32_t>>& edges);
  void CountJCoverage();
  // Per node checked: its knowledge lies in the closed H box.
  const std::vector<std::uint8_t>& safe() const;
  std::string Name(std::uint32_t v) const;
  std::vector<std::int64_t> Current(std::uint32_t v) const;
  const std::optional<std::vector<std::int64_t>>& first_uncovered() const;

 private:
  std::unique_ptr<certificate::MemoryCertifier> certifier_;
};

}  // namespace qsc::synth
