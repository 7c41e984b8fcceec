#pragma once
// Wall time of a phase, for the results' `*_seconds` figures.

#include <chrono>

namespace qsc::synth {

inline double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace qsc::synth
