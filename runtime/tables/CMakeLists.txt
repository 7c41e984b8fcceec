# Controller tables (memoryless and memory L): JSON and .qsct binary, lookup.
qsc_component(runtime tables
  SOURCES src/table.cpp src/table_binary.cpp src/memory_table.cpp src/memory_table_binary.cpp src/qsct_format.cpp
  PRIVATE qsc::runtime_base nlohmann_json::nlohmann_json)
