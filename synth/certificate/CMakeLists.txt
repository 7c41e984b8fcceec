# The independent certificate of a table, in one process or on ranks: its own exact geometry
# (CGAL's exact LPs), its own graphs (Boost.Graph); never the abstraction, games or memory.
qsc_component(synth certificate
  SOURCES src/meeting_condition.cpp src/guided_lp.cpp src/window_program.cpp src/closed_loop_checks.cpp src/entry_successors.cpp src/certify.cpp
          src/certify_memory.cpp src/memory_windows.cpp src/rank_checks.cpp src/distributed_certify.cpp src/distributed_certify_memory.cpp
  USES qsc::synth_ranks
  PRIVATE CGAL::CGAL Boost::graph)
