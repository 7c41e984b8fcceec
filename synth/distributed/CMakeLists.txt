# The pipeline on ranks: each rank's part of the abstraction (cells or nodes), the fixed points
# over ranks, the controller gathered on rank 0.
qsc_component(synth distributed
  SOURCES src/rank_abstraction.cpp src/rank_window_abstraction.cpp src/distributed_fixpoint.cpp
          src/distributed_synthesis.cpp src/distributed_memory_synthesis.cpp
  USES qsc::synth_pipeline)
