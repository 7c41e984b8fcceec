# What processes share: K cut in slabs, the exchange between ranks (in process; MPI in synth/mpi),
# the words they send.
qsc_component(synth ranks
  SOURCES src/rank_exchange.cpp src/slab_partition.cpp
  USES qsc::synth_model)
