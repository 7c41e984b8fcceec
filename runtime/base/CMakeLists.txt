# Exact rationals, JSON-path errors, atomic file writes, interruption, progress lines, exit codes,
# the commands' shared CLI11 conventions.
qsc_component(runtime base
  SOURCES src/rational.cpp src/json_tree.cpp src/atomic_write.cpp src/interruption.cpp src/progress.cpp
  USES PkgConfig::GMPXX CLI11::CLI11
  PRIVATE nlohmann_json::nlohmann_json Threads::Threads)
