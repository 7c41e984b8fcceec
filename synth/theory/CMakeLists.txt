# The closed-form theory of analyze and its explicit controller (never the games).
qsc_component(synth theory
  SOURCES src/theory.cpp
  USES qsc::synth_model
  PRIVATE Eigen3::Eigen)
