#include "qsc/synth/ranks/rank_exchange.hpp"

#include <gtest/gtest.h>

#include <thread>

namespace qsc::synth {
namespace {

// Three rounds among four threads: each list reaches exactly its rank, in sender order, and the
// sums count every rank's value.
TEST(InProcessExchanges, DeliverEachListToItsRankAndSum) {
  constexpr unsigned kRanks = 4;
  auto exchanges = InProcessExchanges(kRanks);
  std::vector<std::vector<std::vector<std::uint64_t>>> received(kRanks);
  std::vector<std::vector<std::uint64_t>> sums(kRanks);
  std::vector<std::thread> threads;
  for (unsigned r = 0; r < kRanks; ++r)
    threads.emplace_back([&, r] {
      RankExchange& x = *exchanges[r];
      for (std::uint64_t round = 0; round < 3; ++round) {
        std::vector<std::vector<std::uint64_t>> outgoing(kRanks);
        for (unsigned s = 0; s < kRanks; ++s)
          for (unsigned k = 0; k <= (r + s + round) % 3; ++k) outgoing[s].push_back(100 * r + 10 * s + round);
        received[r].push_back(x.Exchange(outgoing));
        sums[r].push_back(x.Sum(r + round));
      }
    });
  for (std::thread& t : threads) t.join();
  for (unsigned r = 0; r < kRanks; ++r) {
    EXPECT_EQ(exchanges[r]->rank(), r);
    EXPECT_EQ(exchanges[r]->ranks(), kRanks);
    for (std::uint64_t round = 0; round < 3; ++round) {
      std::vector<std::uint64_t> expected;
      for (unsigned s = 0; s < kRanks; ++s)
        if (s != r)
          for (unsigned k = 0; k <= (s + r + round) % 3; ++k) expected.push_back(100 * s + 10 * r + round);
      EXPECT_EQ(received[r][round], expected) << "rank " << r << ", round " << round;
      EXPECT_EQ(sums[r][round], 0 + 1 + 2 + 3 + kRanks * round);
    }
  }
}

}  // namespace
}  // namespace qsc::synth
