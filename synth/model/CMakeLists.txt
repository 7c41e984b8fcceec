# The problem: exact numbers, the spec and its grid, exact polyhedra, the memory budget, what
# every table carries of the spec.
qsc_component(synth model
  SOURCES src/exact.cpp src/spec.cpp src/grid.cpp src/memory_budget.cpp src/polyhedron.cpp src/table_header.cpp
  USES qsc::runtime_base qsc::runtime_tables qsc::runtime_simulation PkgConfig::GMPXX)
