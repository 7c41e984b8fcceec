#include "closed_loop_checks.hpp"

#include <boost/graph/strong_components.hpp>
#include <boost/property_map/property_map.hpp>

#include <algorithm>
#include <limits>

namespace qsc::synth::certificate {

Check Condense(const Graph& graph, std::uint32_t count, Condensation& out) {
  out.component.assign(count, 0);
  out.components =
      count ? boost::strong_components(
                  graph, boost::make_iterator_property_map(out.component.begin(), boost::get(boost::vertex_index, graph)))
            : 0;
  // Tarjan's algorithm completes a component after every component it reaches, so the numbering is
  // a reverse topological order of the condensation; checked here rather than assumed.
  out.self_loop.assign(count, 0);
  for (std::uint32_t e = 0; e < count; ++e) {
    for (auto [t, end] = boost::adjacent_vertices(e, graph); t != end; ++t) {
      if (out.component[*t] > out.component[e])
        return Failure{"internal: strong components not in reverse topological order", std::nullopt};
      out.self_loop[e] = out.self_loop[e] || *t == e;
    }
  }
  out.order.assign(count, 0);
  out.first.assign(out.components + 1, 0);
  for (std::uint32_t e = 0; e < count; ++e) ++out.first[out.component[e] + 1];
  for (std::uint32_t c = 0; c < out.components; ++c) out.first[c + 1] += out.first[c];
  std::vector<std::uint32_t> fill(out.first.begin(), out.first.end() - 1);
  for (std::uint32_t e = 0; e < count; ++e) out.order[fill[out.component[e]]++] = e;
  return std::nullopt;
}

Check CheckCycles(std::uint32_t count, const Condensation& loop, const std::vector<std::uint8_t>& in_region, bool reach,
                  const LoopSubject& subject) {
  for (std::uint32_t e = 0; e < count; ++e) {
    if (!loop.on_cycle(e)) continue;
    if (reach || !in_region[e])
      return Failure{subject.name(e) + " lies on a closed-loop cycle " +
                         (reach ? "that never visits " : "that leaves ") + subject.region,
                     subject.cell(e)};
  }
  return std::nullopt;
}

// Components in increasing number come successors first. Vertices that can reach a cycle
// outside F have no bound.
Check CheckSteps(std::uint32_t count, const Graph& graph, const Condensation& loop,
                 const std::vector<std::uint8_t>& in_region, bool reach, const LoopSubject& subject,
                 Certificate& result) {
  constexpr std::uint32_t kUnbounded = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint8_t> in_f(count, 0);
  std::vector<std::uint32_t> steps(count, kUnbounded);
  for (std::uint32_t c = 0; c < loop.components; ++c) {
    const std::uint32_t* begin = loop.order.data() + loop.first[c];
    const std::uint32_t* end = loop.order.data() + loop.first[c + 1];
    bool closed = true;  // every member in the region with every successor in the component or in F
    for (const std::uint32_t* v = begin; v != end && closed; ++v) {
      closed = in_region[*v] != 0;
      for (auto [t, t_end] = boost::adjacent_vertices(*v, graph); t != t_end && closed; ++t)
        closed = loop.component[*t] == c || in_f[*t];
    }
    if (reach) closed = in_region[*begin] != 0;
    if (closed) {
      for (const std::uint32_t* v = begin; v != end; ++v) in_f[*v] = 1, steps[*v] = 0;
      continue;
    }
    if (loop.on_cycle(*begin)) continue;  // a cycle outside F: unbounded
    const std::uint32_t v = *begin;
    std::uint32_t longest = 0;
    bool bounded = boost::out_degree(v, graph) > 0;
    for (auto [t, t_end] = boost::adjacent_vertices(v, graph); t != t_end && bounded; ++t) {
      bounded = steps[*t] != kUnbounded;
      longest = std::max(longest, steps[*t]);
    }
    if (bounded) steps[v] = longest + 1;
  }
  for (std::uint32_t e = 0; e < count; ++e) {
    const std::optional<std::uint32_t> claim = subject.claim(e);
    const bool bounded = steps[e] != kUnbounded;
    if (bounded) {
      result.max_steps = std::max(result.max_steps.value_or(0), steps[e]);
    } else {
      ++result.unbounded_entries;
    }
    if (bounded ? claim != steps[e] : claim.has_value())
      return Failure{subject.name(e) + " claims steps " + (claim ? std::to_string(*claim) : std::string("null")) +
                         ", the closed loop needs " + (bounded ? std::to_string(steps[e]) : std::string("unbounded")),
                     subject.cell(e)};
  }
  return std::nullopt;
}

}  // namespace qsc::synth::certificate
