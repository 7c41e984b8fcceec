# The synthesis engine, one folder and one target per component (docs/architecture.md). A component
# sees only the headers of the components it USES, so the dependency rules are checked by the build.
include(QscComponent)
set(QSC_SYNTH_COMPONENTS model ranks abstraction games memory theory certificate pipeline distributed outputs)
foreach(component IN LISTS QSC_SYNTH_COMPONENTS)
  add_subdirectory(${component})
endforeach()
qsc_library(synth ${QSC_SYNTH_COMPONENTS})
target_link_libraries(qsc_synth INTERFACE qsc::runtime nlohmann_json::nlohmann_json)

# The RankExchange over MPI, the only code that includes mpi.h (not installed).
if(MPI_C_FOUND)
  add_subdirectory(mpi)
endif()

add_executable(qsc-synth app/qsc_synth.cpp)
target_link_libraries(qsc-synth PRIVATE qsc::synth CLI11::CLI11)
target_compile_definitions(qsc-synth PRIVATE QSC_VERSION="${PROJECT_VERSION}" QSC_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
if(MPI_C_FOUND)
  # `synth` under mpirun runs distributed; started otherwise, qsc-synth never initialises MPI.
  target_link_libraries(qsc-synth PRIVATE qsc::mpi)
  target_compile_definitions(qsc-synth PRIVATE QSC_HAVE_MPI)
endif()
install(TARGETS qsc-synth EXPORT qscTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
