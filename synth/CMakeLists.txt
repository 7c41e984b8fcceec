add_library(qsc_synth
  src/exact.cpp
  src/spec.cpp
  src/memory_budget.cpp
  src/grid.cpp
  src/image_shape.cpp
  src/rank_abstraction.cpp
  src/rank_window_abstraction.cpp
  src/rank_exchange.cpp
  src/slab_partition.cpp
  src/successor_patterns.cpp
  src/abstraction.cpp
  src/distributed_fixpoint.cpp
  src/fixpoint.cpp
  src/controller.cpp
  src/c_header.cpp
  src/meeting_condition.cpp
  src/polyhedron.cpp
  src/window_abstraction.cpp
  src/window_patterns.cpp
  src/knowledge.cpp
  src/memory_controller.cpp
  src/closed_loop_checks.cpp
  src/entry_successors.cpp
  src/certify.cpp
  src/distributed_certify.cpp
  src/rank_checks.cpp
  src/distributed_certify_memory.cpp
  src/certify_memory.cpp
  src/synthesis.cpp
  src/distributed_synthesis.cpp
  src/distributed_memory_synthesis.cpp
  src/memory_summary.cpp
  src/theory.cpp
  src/sweep.cpp
  src/report.cpp
  src/outputs.cpp)
add_library(qsc::synth ALIAS qsc_synth)
set_target_properties(qsc_synth PROPERTIES EXPORT_NAME synth)
target_compile_features(qsc_synth PUBLIC cxx_std_20)
target_include_directories(qsc_synth PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(qsc_synth
  PUBLIC qsc::runtime PkgConfig::GMPXX nlohmann_json::nlohmann_json
  PRIVATE CGAL::CGAL Boost::graph Threads::Threads Eigen3::Eigen)
target_compile_options(qsc_synth PRIVATE -Wall -Wextra)

# The RankExchange over MPI, the only code that includes mpi.h.
if(MPI_C_FOUND)
  add_library(qsc_mpi STATIC src/mpi_exchange.cpp)
  add_library(qsc::mpi ALIAS qsc_mpi)
  target_link_libraries(qsc_mpi PUBLIC qsc::synth PRIVATE MPI::MPI_C)
  target_compile_options(qsc_mpi PRIVATE -Wall -Wextra)
  # The C API only: the C++ bindings Open MPI would pull in are deprecated and need their own library.
  target_compile_definitions(qsc_mpi PRIVATE OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
endif()

add_executable(qsc-synth app/qsc_synth.cpp)
target_link_libraries(qsc-synth PRIVATE qsc::synth CLI11::CLI11)
if(MPI_C_FOUND)
  # `synth` under mpirun runs distributed; started otherwise, qsc-synth never initialises MPI.
  target_link_libraries(qsc-synth PRIVATE qsc::mpi)
  target_compile_definitions(qsc-synth PRIVATE QSC_HAVE_MPI)
endif()

install(TARGETS qsc_synth qsc-synth EXPORT qscTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
