# The RankExchange over MPI (Open MPI's C API), the only code that includes mpi.h.
add_library(qsc_mpi STATIC src/mpi_exchange.cpp)
add_library(qsc::mpi ALIAS qsc_mpi)
target_include_directories(qsc_mpi PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qsc_mpi PUBLIC qsc::synth_ranks PRIVATE MPI::MPI_C)
target_compile_options(qsc_mpi PRIVATE -Wall -Wextra)
# The C API only: the C++ bindings Open MPI would pull in are deprecated and need their own library.
target_compile_definitions(qsc_mpi PRIVATE OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
