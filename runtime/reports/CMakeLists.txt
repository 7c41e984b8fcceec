# SVG figures and the HTML report page, and the simulation's report.
qsc_component(runtime reports
  SOURCES src/svg.cpp src/report_page.cpp src/simulation_report.cpp
  USES qsc::runtime_simulation
  PRIVATE qsc::runtime_quantizer nlohmann_json::nlohmann_json)
