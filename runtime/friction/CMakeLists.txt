# The friction-identifying tracking loop of Makkar et al. on Euler-Lagrange plants, and the reading
# of the runtime's JSON configs (testbed, cascade).
qsc_component(runtime friction
  SOURCES src/models.cpp src/tracking.cpp src/plant.cpp src/experiment.cpp src/testbed.cpp
  USES qsc::runtime_base Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE qsc::runtime_reports)
