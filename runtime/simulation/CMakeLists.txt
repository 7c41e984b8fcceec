# The linear system in double precision and the closed loop with a table, with exact replay.
qsc_component(runtime simulation
  SOURCES src/system.cpp src/closed_loop.cpp
  USES qsc::runtime_base qsc::runtime_tables
  PRIVATE qsc::runtime_quantizer)
