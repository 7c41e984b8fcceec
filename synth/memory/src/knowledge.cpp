#include "qsc/synth/memory/knowledge.hpp"

#include <algorithm>
#include <stdexcept>

namespace qsc::synth {

CellIndex WindowCell(const Window& window, std::size_t n, std::size_t s) {
  const auto begin = window.begin() + static_cast<std::ptrdiff_t>(s * (n + 1));
  return CellIndex(begin, begin + static_cast<std::ptrdiff_t>(n));
}

Polyhedron WindowKnowledge(const Spec& spec, const Window& window) {
  const std::size_t n = spec.n();
  Polyhedron knowledge = Polyhedron::Cell(spec, WindowCell(window, n, 0));
  for (std::size_t s = 1; s * (n + 1) < window.size(); ++s) {
    const RationalVector& u = spec.inputs[static_cast<std::size_t>(window[s * (n + 1) - 1])];
    RationalVector bu(n, Rational(0));
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < u.size(); ++j) bu[i] += spec.B[i][j] * u[j];
    knowledge = knowledge.Image(spec.A, bu, spec.disturbance);
    knowledge.Intersect(Polyhedron::Cell(spec, WindowCell(window, n, s)));
    knowledge.RemoveRedundant();
  }
  return knowledge;
}

std::vector<RationalVector> PolygonVertices(const Polyhedron& polygon) {
  if (polygon.dimension() != 2) throw std::invalid_argument("PolygonVertices: a polyhedron in the plane");
  if (polygon.Empty()) return {};
  // Every vertex of the closure is where two face lines cross and every row holds (non-strictly).
  const std::vector<LinearRow>& rows = polygon.rows();
  std::vector<RationalVector> vertices;
  for (std::size_t i = 0; i < rows.size(); ++i)
    for (std::size_t j = i + 1; j < rows.size(); ++j) {
      const LinearRow &p = rows[i], &q = rows[j];
      const Rational det = p.a[0] * q.a[1] - p.a[1] * q.a[0];
      if (det == 0) continue;
      const RationalVector v = {(p.b * q.a[1] - q.b * p.a[1]) / det, (p.a[0] * q.b - q.a[0] * p.b) / det};
      const bool inside = std::all_of(rows.begin(), rows.end(),
                                      [&](const LinearRow& r) { return r.a[0] * v[0] + r.a[1] * v[1] <= r.b; });
      if (inside && std::find(vertices.begin(), vertices.end(), v) == vertices.end()) vertices.push_back(v);
    }
  // Counter-clockwise around the centroid, from the direction of +x: exact half-plane and cross tests.
  RationalVector centre(2, Rational(0));
  for (const RationalVector& v : vertices)
    for (std::size_t i = 0; i < 2; ++i) centre[i] += v[i] / static_cast<long>(vertices.size());
  auto lower_half = [&](const RationalVector& v) {
    return v[1] < centre[1] || (v[1] == centre[1] && v[0] < centre[0]);
  };
  std::sort(vertices.begin(), vertices.end(), [&](const RationalVector& a, const RationalVector& b) {
    if (lower_half(a) != lower_half(b)) return !lower_half(a);
    return (a[0] - centre[0]) * (b[1] - centre[1]) - (a[1] - centre[1]) * (b[0] - centre[0]) > 0;
  });
  return vertices;
}

Rational PolygonArea(const std::vector<RationalVector>& vertices) {
  Rational twice(0);
  for (std::size_t k = 0; k < vertices.size(); ++k) {
    const RationalVector &a = vertices[k], &b = vertices[(k + 1) % vertices.size()];
    twice += a[0] * b[1] - a[1] * b[0];
  }
  return twice / 2;
}

}  // namespace qsc::synth
