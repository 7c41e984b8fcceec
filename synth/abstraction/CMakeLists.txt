# The finite abstraction: a cell's image shape, exact successor patterns by translation class.
qsc_component(synth abstraction
  SOURCES src/image_shape.cpp src/successor_patterns.cpp src/abstraction.cpp
  USES qsc::synth_model
  PRIVATE Threads::Threads)
