#pragma once
/// The knowledge of an output window recomputed from the window alone (for the report and the
/// memory sweep), and the exact outline of a planar polyhedron.

#include <vector>

#include "qsc/synth/memory/window_abstraction.hpp"
#include "qsc/synth/model/polyhedron.hpp"

namespace qsc::synth {

/// Cell s of a window over n axes (0: the oldest).
CellIndex WindowCell(const Window& window, std::size_t n, std::size_t s);

/// The states consistent with a window (c_1, u_1, …, c_l): the cell of c_1, then per step its
/// image under A, B·u_s and the disturbance, intersected with the cell of c_{s+1}.
Polyhedron WindowKnowledge(const Spec& spec, const Window& window);

/// The vertices of the closure of a bounded polyhedron in the plane, exact, counter-clockwise
/// (one or two for a point or a segment); empty when the polyhedron is empty.
std::vector<RationalVector> PolygonVertices(const Polyhedron& polygon);

/// The area of a polygon given by its vertices in order (positive when counter-clockwise).
Rational PolygonArea(const std::vector<RationalVector>& vertices);

}  // namespace qsc::synth
