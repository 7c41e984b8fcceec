# Exact rationals, JSON-path errors, atomic file writes, interruption, progress lines, exit codes.
qsc_component(runtime base
  SOURCES src/rational.cpp src/json_tree.cpp src/atomic_write.cpp src/interruption.cpp src/progress.cpp
  USES PkgConfig::GMPXX
  PRIVATE nlohmann_json::nlohmann_json Threads::Threads)
