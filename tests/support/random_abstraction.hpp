#pragma once
// Random explicit abstractions for the fixed-point and controller tests.

#include <random>

#include "qsc/synth/abstraction/abstraction.hpp"
#include "test_support.hpp"

namespace qsc::synth::testing {

struct RandomGame {
  Abstraction abstraction;
  CellSet h;
};

inline RandomGame MakeRandomGame(std::mt19937& rng) {
  std::uniform_int_distribution<int> cell_count(4, 40), input_count(1, 4), fanout(1, 3);
  std::bernoulli_distribution out(0.15), in_h(0.5);
  const std::uint32_t cells = static_cast<std::uint32_t>(cell_count(rng));
  const std::uint32_t inputs = static_cast<std::uint32_t>(input_count(rng));
  std::uniform_int_distribution<std::uint32_t> target(0, cells - 1);
  std::vector<std::vector<std::uint32_t>> successors;
  std::vector<std::uint8_t> out_flags;
  for (std::uint32_t p = 0; p < cells * inputs; ++p) {
    std::vector<std::uint32_t> list;
    const bool leaves = out(rng);
    if (!leaves) {
      for (int k = fanout(rng); k > 0; --k) list.push_back(target(rng));
      std::sort(list.begin(), list.end());
      list.erase(std::unique(list.begin(), list.end()), list.end());
    }
    successors.push_back(std::move(list));
    out_flags.push_back(leaves);
  }
  RandomGame game{Abstraction::FromSuccessors(Grid(CellRange{{0}, {static_cast<std::int64_t>(cells) - 1}}), inputs,
                                              successors, out_flags),
                  CellSet(cells, 0)};
  for (auto& f : game.h) f = in_h(rng);
  return game;
}

}  // namespace qsc::synth::testing
