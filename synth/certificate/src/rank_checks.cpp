#include "rank_checks.hpp"

#include <algorithm>

#include "closed_loop_checks.hpp"

namespace qsc::synth::certificate {
namespace {

// A failure as words, its length first, to travel to rank 0.
void AppendFailure(const Failure& failure, std::vector<std::uint64_t>& words) {
  const std::size_t at = words.size();
  words.push_back(0);
  words.push_back(failure.undecided);
  words.push_back(failure.cell ? failure.cell->size() + 1 : 0);
  if (failure.cell)
    for (std::int64_t x : *failure.cell) words.push_back(static_cast<std::uint64_t>(x));
  for (char c : failure.what) words.push_back(static_cast<unsigned char>(c));
  words[at] = words.size() - at;
}

Failure FailureAt(const std::vector<std::uint64_t>& words, std::size_t begin) {
  Failure failure;
  failure.undecided = words[begin + 1] != 0;
  std::size_t at = begin + 3;
  if (words[begin + 2] != 0) {
    failure.cell.emplace();
    for (; at < begin + 2 + words[begin + 2]; ++at) failure.cell->push_back(static_cast<std::int64_t>(words[at]));
  }
  for (; at < begin + words[begin]; ++at) failure.what.push_back(static_cast<char>(words[at]));
  return failure;
}

// The lowest rank's refutation, else the lowest rank's failure to decide: a fault found anywhere
// settles the verdict.
Failure FirstFailure(const std::vector<std::uint64_t>& words) {
  for (std::size_t at = 0; at < words.size(); at += words[at])
    if (words[at + 1] == 0) return FailureAt(words, at);
  return FailureAt(words, 0);
}

}  // namespace

Check Agree(const Check& mine, RankExchange& exchange) {
  if (exchange.Sum(mine.has_value()) == 0) return std::nullopt;
  std::vector<std::uint64_t> words;
  if (mine) AppendFailure(*mine, words);
  words = GatherOnRankZero(std::move(words), exchange);
  if (exchange.rank() != 0) return Failure{"another rank's check failed", std::nullopt};
  return FirstFailure(words);
}

unsigned Ownership::Owner(const std::int64_t* cell) const {
  const std::size_t a = partition_.axis();
  return partition_.Owner(std::clamp(cell[a], k_.lower[a], k_.upper[a]));
}

void Ownership::JCells(unsigned rank, const CellRanges& ranges, std::vector<std::int64_t>& lo,
                       std::vector<std::int64_t>& hi) const {
  lo = ranges.j_lo;
  hi = ranges.j_hi;
  const std::size_t a = partition_.axis();
  const LayerRange layers = partition_.Layers(rank);
  if (layers.empty()) {
    hi[a] = lo[a] - 1;
    return;
  }
  if (layers.first > k_.lower[a]) lo[a] = std::max(lo[a], layers.first);
  if (layers.end - 1 < k_.upper[a]) hi[a] = std::min(hi[a], layers.end - 1);
}

std::optional<std::string> ClaimContradiction(std::uint32_t claim, bool in_region, bool reach, const SuccessorClaims& s,
                                              const ClaimSubject& subject) {
  if (reach && in_region)  // the run is over: the successors' claims do not matter
    return claim != 0 ? std::optional<std::string>(", the closed loop needs 0") : std::nullopt;
  if (claim == 0) {
    if (!in_region) return " outside " + subject.region;
    if (!s.all_zero())
      return ", but its successor " + (s.null_successor ? *s.null_successor : s.nonzero_successor->first) + " claims " +
             (s.null_successor ? "null" : std::to_string(s.nonzero_successor->second));
    return std::nullopt;
  }
  if (claim != kNoBound) {
    if (s.count == 0) return ", the closed loop needs unbounded";
    if (s.null_successor) return ", but its successor " + *s.null_successor + " claims null";
    if (s.largest + 1 != claim) return ", but its successors claim at most " + std::to_string(s.largest);
    if (in_region && s.all_zero()) return ", the closed loop needs 0";
    return std::nullopt;
  }
  if (reach)
    return ", but a reach controller brings every " + subject.kind + " into " + subject.region +
           " in a bounded number of steps";
  if (!s.null_successor) return ", but its successors all claim a bound (at most " + std::to_string(s.largest) + ")";
  return std::nullopt;
}

Check CheckUnboundedPart(const std::vector<std::uint64_t>& records, const std::function<std::string(std::uint64_t)>& name,
                         const std::function<std::vector<std::int64_t>(std::uint64_t)>& cell, const std::string& region) {
  std::vector<std::pair<std::uint64_t, std::size_t>> vertices;  // (id, record offset), by id
  for (std::size_t at = 0; at < records.size(); at += 4 + records[at + 3]) vertices.emplace_back(records[at], at);
  std::sort(vertices.begin(), vertices.end());
  const auto count = static_cast<std::uint32_t>(vertices.size());
  auto vertex_of = [&](std::uint64_t id) {
    return static_cast<std::uint32_t>(
        std::lower_bound(vertices.begin(), vertices.end(), std::pair<std::uint64_t, std::size_t>{id, 0}) - vertices.begin());
  };
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  std::vector<std::uint8_t> in_h(count), eligible(count);
  for (std::uint32_t v = 0; v < count; ++v) {
    const std::size_t at = vertices[v].second;
    in_h[v] = records[at + 1] != 0;
    eligible[v] = in_h[v] && records[at + 2] != 0;
    for (std::uint64_t s = 0; s < records[at + 3]; ++s) edges.emplace_back(v, vertex_of(records[at + 4 + s]));
  }
  if (edges.size() >= std::numeric_limits<std::uint32_t>::max())
    return Undecided("the closed loop among the entries without a bound has more than 2^32 - 1 transitions");
  std::sort(edges.begin(), edges.end());
  const Graph graph(boost::edges_are_sorted, edges.begin(), edges.end(), count);
  Condensation loop;
  if (Check failed = Condense(graph, count, loop)) return failed;
  const LoopSubject subject{[&](std::uint32_t v) { return name(vertices[v].first); },
                            [&](std::uint32_t v) { return cell(vertices[v].first); },
                            [](std::uint32_t) { return std::optional<std::uint32_t>(); }, region};
  if (Check failed = CheckCycles(count, loop, in_h, false, subject)) return failed;
  // The largest part closed under null successors whose bounded successors all lie in Z, taken
  // component by component, successors first.
  std::vector<std::uint8_t> in_f(count, 0);
  for (std::uint32_t c = 0; c < loop.components; ++c) {
    const std::uint32_t* begin = loop.order.data() + loop.first[c];
    const std::uint32_t* end = loop.order.data() + loop.first[c + 1];
    bool closed = true;
    for (const std::uint32_t* v = begin; v != end && closed; ++v) {
      closed = eligible[*v] != 0;
      for (auto [t, t_end] = boost::adjacent_vertices(*v, graph); t != t_end && closed; ++t)
        closed = loop.component[*t] == c || in_f[*t];
    }
    if (closed)
      for (const std::uint32_t* v = begin; v != end; ++v) in_f[*v] = 1;
  }
  for (std::uint32_t v = 0; v < count; ++v)
    if (in_f[v]) return Failure{subject.name(v) + " claims steps null, the closed loop needs 0", subject.cell(v)};
  return std::nullopt;
}

}  // namespace qsc::synth::certificate
