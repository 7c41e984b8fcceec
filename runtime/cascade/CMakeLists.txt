# A symbolic supervisor (a controller table) over the friction-identifying loop.
qsc_component(runtime cascade
  SOURCES src/symbol_reference.cpp src/cascade.cpp src/cascade_report.cpp
  USES qsc::runtime_friction qsc::runtime_simulation
  PRIVATE qsc::runtime_quantizer qsc::runtime_reports nlohmann_json::nlohmann_json Threads::Threads)
