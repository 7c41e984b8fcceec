# The games on an abstraction: the fixed points and the controller chosen from them.
qsc_component(synth games
  SOURCES src/fixpoint.cpp src/controller.cpp
  USES qsc::synth_abstraction)
