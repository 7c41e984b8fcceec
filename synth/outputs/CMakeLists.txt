# What synth writes: the report (JSON + HTML), the tables, the C header.
qsc_component(synth outputs
  SOURCES src/report.cpp src/outputs.cpp src/c_header.cpp
  USES qsc::synth_pipeline
  PRIVATE qsc::runtime_reports nlohmann_json::nlohmann_json)
