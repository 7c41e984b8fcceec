# Output words of memory L: the window abstraction, its knowledge, the machine table.
qsc_component(synth memory
  SOURCES src/window_abstraction.cpp src/window_patterns.cpp src/planar_filter.cpp src/knowledge.cpp src/memory_controller.cpp
  USES qsc::synth_games)
