#include "qsc/synth/ranks/rank_exchange.hpp"

#include <barrier>
#include <numeric>

#include "qsc/synth/model/memory_budget.hpp"

namespace qsc::synth {
namespace {

// What the threads share: one mailbox per (sender, receiver), one slot per rank for sums.
struct SharedBoard {
  explicit SharedBoard(unsigned ranks) : mail(ranks, std::vector<std::vector<std::uint64_t>>(ranks)), values(ranks), sync(ranks) {}
  std::vector<std::vector<std::vector<std::uint64_t>>> mail;
  std::vector<std::uint64_t> values;
  std::barrier<> sync;
};

class InProcessExchange final : public RankExchange {
 public:
  InProcessExchange(std::shared_ptr<SharedBoard> board, unsigned rank) : board_(std::move(board)), rank_(rank) {}
  unsigned rank() const override { return rank_; }
  unsigned ranks() const override { return static_cast<unsigned>(board_->values.size()); }

  std::vector<std::uint64_t> Exchange(const std::vector<std::vector<std::uint64_t>>& outgoing) override {
    for (unsigned s = 0; s < ranks(); ++s)
      if (s != rank_ && s < outgoing.size()) board_->mail[rank_][s] = outgoing[s];
    board_->sync.arrive_and_wait();  // every list posted
    std::vector<std::uint64_t> incoming;
    for (unsigned s = 0; s < ranks(); ++s) {
      if (s == rank_) continue;
      std::vector<std::uint64_t>& box = board_->mail[s][rank_];
      incoming.insert(incoming.end(), box.begin(), box.end());
      box.clear();
    }
    board_->sync.arrive_and_wait();  // every list read before the next exchange posts
    return incoming;
  }

  std::uint64_t Sum(std::uint64_t value) override {
    board_->values[rank_] = value;
    board_->sync.arrive_and_wait();
    const std::uint64_t sum = std::accumulate(board_->values.begin(), board_->values.end(), std::uint64_t{0});
    board_->sync.arrive_and_wait();
    return sum;
  }

 private:
  std::shared_ptr<SharedBoard> board_;
  unsigned rank_;
};

}  // namespace

std::vector<std::uint64_t> GatherOnRankZero(std::vector<std::uint64_t> mine, RankExchange& exchange) {
  std::vector<std::vector<std::uint64_t>> outgoing(exchange.ranks());
  if (exchange.rank() != 0) outgoing[0] = std::move(mine);
  std::vector<std::uint64_t> received = exchange.Exchange(outgoing);
  if (exchange.rank() != 0) return {};
  mine.insert(mine.end(), received.begin(), received.end());
  return mine;
}

std::vector<std::unique_ptr<RankExchange>> InProcessExchanges(unsigned ranks) {
  auto board = std::make_shared<SharedBoard>(ranks);
  std::vector<std::unique_ptr<RankExchange>> exchanges;
  for (unsigned r = 0; r < ranks; ++r) exchanges.push_back(std::make_unique<InProcessExchange>(board, r));
  return exchanges;
}

void ThrowIfAnyRankRefuses(const std::string& refusal, const std::string& json_path, RankExchange& exchange) {
  if (exchange.Sum(!refusal.empty()) == 0) return;
  // The reasons travel to rank 0 one character per word (they are short), each ended by a 0.
  std::vector<std::uint64_t> mine(refusal.begin(), refusal.end());
  if (!refusal.empty()) mine.push_back(0);
  const std::vector<std::uint64_t> text = GatherOnRankZero(std::move(mine), exchange);
  std::string first;
  for (std::size_t i = 0; i < text.size() && text[i] != 0; ++i) first.push_back(static_cast<char>(text[i]));
  throw BudgetExceeded(json_path, exchange.rank() == 0 ? first : refusal.empty() ? "another rank's part is too large" : refusal);
}

}  // namespace qsc::synth
