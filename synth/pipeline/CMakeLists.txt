# The whole pipeline on one spec (abstraction, games, controller, certificate) and the sweeps.
qsc_component(synth pipeline
  SOURCES src/synthesis.cpp src/memory_summary.cpp src/sweep.cpp
  USES qsc::synth_memory qsc::synth_certificate qsc::synth_theory
  PRIVATE qsc::runtime_reports nlohmann_json::nlohmann_json)
