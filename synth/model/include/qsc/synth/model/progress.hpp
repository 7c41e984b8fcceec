#pragma once
/// How the engine's long computations report how far they are.

#include <cstdint>
#include <functional>
#include <string_view>

namespace qsc::synth {

/// Called as a computation goes, from any of its threads: its current step, what the step counts,
/// and the count so far of the step's total. It may throw to stop the computation (a caller's
/// timeout or Ctrl-C): the computation's threads end at their next report and it throws that.
using StepProgress =
    std::function<void(std::string_view step, std::string_view unit, std::uint64_t done, std::uint64_t total)>;

}  // namespace qsc::synth
