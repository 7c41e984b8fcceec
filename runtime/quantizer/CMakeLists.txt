# The output quantizer: a state's cell, exactly on the half-open faces.
qsc_component(runtime quantizer
  SOURCES src/quantizer.cpp
  USES qsc::runtime_base
  PRIVATE qsc::runtime_tables)
