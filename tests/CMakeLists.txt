find_package(GTest REQUIRED)
include(GoogleTest)

# The suites mirror the components (tests/<library>/<component>/); the commands' end-to-end tests
# are in tests/commands/, the helpers they share in tests/support/.
set(QSC_TESTS
    runtime/base:rational,json_tree,atomic_write,interruption,progress
    runtime/tables:table,table_binary,memory_table,memory_table_binary
    runtime/quantizer:quantizer
    runtime/simulation:system,closed_loop
    runtime/reports:svg,report_page
    runtime/friction:friction
    runtime/cascade:symbol_reference,cascade,cascade_report
    synth/model:exact,spec,grid,memory_budget,interval
    synth/ranks:slab_partition,rank_exchange
    synth/abstraction:image_shape,successor_patterns,abstraction
    synth/games:fixpoint,controller
    synth/memory:window_abstraction,knowledge,memory_reference
    synth/theory:theory
    synth/certificate:certify,certify_memory,distributed_certify
    synth/pipeline:sweep
    synth/distributed:rank_abstraction,distributed_fixpoint,distributed_synthesis,rank_window_abstraction
    synth/outputs:c_header,report
    commands:end_to_end,error_catalogue
    fuzz:fuzz_targets)
foreach(folder_tests IN LISTS QSC_TESTS)
  string(REPLACE ":" ";" parts "${folder_tests}")
  list(GET parts 0 folder)
  list(GET parts 1 names)
  string(REPLACE "," ";" names "${names}")
  foreach(name IN LISTS names)
    add_executable(${name}_test ${folder}/${name}_test.cpp)
    target_include_directories(${name}_test PRIVATE support)
    target_link_libraries(${name}_test PRIVATE qsc::synth GTest::gtest_main nlohmann_json::nlohmann_json)
    target_compile_definitions(${name}_test PRIVATE
      QSC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      QSC_VERSION="${PROJECT_VERSION}"
      QSC_SYNTH_EXE="$<TARGET_FILE:qsc-synth>"
      QSC_EMBEDDED_EXE="$<TARGET_FILE:embedded_lookup>"
      QSC_RUN_EXE="$<TARGET_FILE:qsc-run>")
    gtest_discover_tests(${name}_test DISCOVERY_TIMEOUT 60)
  endforeach()
endforeach()
add_subdirectory(architecture)

add_dependencies(end_to_end_test qsc-synth qsc-run)
add_dependencies(error_catalogue_test qsc-synth qsc-run)
add_dependencies(cascade_test qsc-synth)
add_dependencies(cascade_report_test qsc-synth)
target_link_libraries(fuzz_targets_test PRIVATE qsc_fuzz_targets)
add_dependencies(c_header_test embedded_lookup)
# The memory reference decides with CGAL's exact LP solver directly (qsc::synth keeps CGAL private).
# So do the tests that build memory tables from it (certify_memory; memory_table_builder.hpp).
foreach(name IN ITEMS memory_reference certify_memory memory_table memory_table_binary c_header closed_loop end_to_end)
  target_link_libraries(${name}_test PRIVATE CGAL::CGAL)
endforeach()
# specs/schema.json against the reader, with Debian's python3-jsonschema (tools/setup installs it).
if(QSC_SYSTEM_PYTHON3)
  execute_process(COMMAND ${QSC_SYSTEM_PYTHON3} -c "import jsonschema" RESULT_VARIABLE no_jsonschema OUTPUT_QUIET ERROR_QUIET)
endif()
if(QSC_SYSTEM_PYTHON3 AND no_jsonschema EQUAL 0)
  add_test(NAME Schema.AgreesWithTheReaderAndTheShippedSpecs
           COMMAND ${QSC_SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/commands/schema_test.py $<TARGET_FILE:qsc-synth> ${PROJECT_SOURCE_DIR})
else()
  # A check that cannot run is a failure, not a silent skip.
  add_test(NAME Schema.AgreesWithTheReaderAndTheShippedSpecs
           COMMAND ${CMAKE_COMMAND} -E echo "python3-jsonschema not found (tools/setup installs it)")
  set_tests_properties(Schema.AgreesWithTheReaderAndTheShippedSpecs PROPERTIES WILL_FAIL TRUE)
endif()

if(QSC_BUILD_PYTHON AND NOT TARGET qsc_python)
  add_test(NAME Python.Bindings COMMAND ${CMAKE_COMMAND} -E echo "pybind11 not found (tools/setup installs python3-pybind11)")
  set_tests_properties(Python.Bindings PROPERTIES WILL_FAIL TRUE)
endif()
if(TARGET qsc_python)
  add_test(NAME Python.Bindings COMMAND ${QSC_SYSTEM_PYTHON3} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(Python.Bindings PROPERTIES ENVIRONMENT
    "PYTHONPATH=$<TARGET_FILE_DIR:qsc_python>;QSC_SOURCE_DIR=${PROJECT_SOURCE_DIR};QSC_SYNTH=$<TARGET_FILE:qsc-synth>;MPLBACKEND=Agg")
endif()

add_test(NAME Package.DebUnpacksAndItsCommandsRun
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/commands/package_test.sh ${CMAKE_CPACK_COMMAND} ${PROJECT_BINARY_DIR} ${PROJECT_VERSION}
                 ${PROJECT_SOURCE_DIR}/specs/scalar_unstable.json ${CMAKE_COMMAND} ${CMAKE_CXX_COMPILER}
                 "${CMAKE_CXX_FLAGS}" "${CMAKE_EXE_LINKER_FLAGS}")
if(TARGET qsc_python)
  set_tests_properties(Package.DebUnpacksAndItsCommandsRun PROPERTIES ENVIRONMENT "QSC_PYTHON=${QSC_SYSTEM_PYTHON3}")
endif()

# The distributed fixed points under mpirun, on 1 to 4 processes (more than the cores: oversubscribed).
if(QSC_WITH_MPI AND MPI_C_FOUND)
  add_executable(mpi_distributed_test synth/distributed/mpi_distributed_test.cpp)
  target_include_directories(mpi_distributed_test PRIVATE support)
  target_link_libraries(mpi_distributed_test PRIVATE qsc::synth qsc::mpi GTest::gtest)
  target_compile_definitions(mpi_distributed_test PRIVATE QSC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  foreach(ranks 1 2 3 4)
    add_test(NAME Mpi.DistributedSolveOn${ranks}Ranks
             COMMAND ${MPIEXEC_EXECUTABLE} --oversubscribe ${MPIEXEC_NUMPROC_FLAG} ${ranks} $<TARGET_FILE:mpi_distributed_test>)
    set_tests_properties(Mpi.DistributedSolveOn${ranks}Ranks PROPERTIES
      ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1" TIMEOUT 300)
    # The command itself: practical stability, reach and invariance, with disturbance, two inputs,
    # three dimensions, K split along its last axis (mpi_invariance), P1, and the memory-2 specs.
    add_test(NAME Mpi.SynthOn${ranks}RanksWritesTheSingleProcessController
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/commands/mpi_synth_test.sh ${MPIEXEC_EXECUTABLE} $<TARGET_FILE:qsc-synth> ${ranks}
                     ${PROJECT_SOURCE_DIR}/specs/canon_unstable.json ${PROJECT_SOURCE_DIR}/specs/double_integrator.json
                     ${PROJECT_SOURCE_DIR}/specs/two_input.json ${PROJECT_SOURCE_DIR}/specs/scalar_unstable.json
                     ${PROJECT_SOURCE_DIR}/specs/canon3.json ${PROJECT_SOURCE_DIR}/specs/bench/P1.json
                     ${PROJECT_SOURCE_DIR}/specs/memory_scalar.json ${PROJECT_SOURCE_DIR}/specs/memory_coarse_velocity.json
                     ${PROJECT_SOURCE_DIR}/specs/memory_position_only.json ${CMAKE_CURRENT_SOURCE_DIR}/data/mpi_reach.json
                     ${CMAKE_CURRENT_SOURCE_DIR}/data/mpi_invariance.json ${CMAKE_CURRENT_SOURCE_DIR}/data/mpi_long_first_axis.json)
    set_tests_properties(Mpi.SynthOn${ranks}RanksWritesTheSingleProcessController PROPERTIES
      ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1" TIMEOUT 600)
  endforeach()
  # The rounding feedback on 3 ranks (double_integrator's rounding basin is empty; mpi_invariance's
  # is 6 % of the maximal one).
  add_test(NAME Mpi.SynthOn3RanksWritesTheSingleProcessRoundingController
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/commands/mpi_synth_test.sh ${MPIEXEC_EXECUTABLE} $<TARGET_FILE:qsc-synth> 3
                   --method rounding ${PROJECT_SOURCE_DIR}/specs/canon_unstable.json ${PROJECT_SOURCE_DIR}/specs/canon3.json
                   ${PROJECT_SOURCE_DIR}/specs/double_integrator.json ${CMAKE_CURRENT_SOURCE_DIR}/data/mpi_invariance.json
                   ${CMAKE_CURRENT_SOURCE_DIR}/data/mpi_reach.json)
  set_tests_properties(Mpi.SynthOn3RanksWritesTheSingleProcessRoundingController PROPERTIES
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1" TIMEOUT 300)
  # `certify` on ranks: synthesized tables, faulted ones, a memory table (rank 0 alone), none.
  foreach(ranks 1 3)
    add_test(NAME Mpi.CertifyOn${ranks}RanksGivesTheSingleProcessVerdict
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/commands/mpi_certify_test.sh ${MPIEXEC_EXECUTABLE} $<TARGET_FILE:qsc-synth> ${ranks}
                     ${PROJECT_SOURCE_DIR}/specs/double_integrator.json ${PROJECT_SOURCE_DIR}/specs/two_input.json
                     ${PROJECT_SOURCE_DIR}/specs/canon3.json ${PROJECT_SOURCE_DIR}/specs/memory_scalar.json
                     ${PROJECT_SOURCE_DIR}/specs/memory_coarse_velocity.json
                     ${CMAKE_CURRENT_SOURCE_DIR}/data/mpi_reach.json ${CMAKE_CURRENT_SOURCE_DIR}/data/mpi_invariance.json)
    set_tests_properties(Mpi.CertifyOn${ranks}RanksGivesTheSingleProcessVerdict PROPERTIES
      ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1" TIMEOUT 600)
  endforeach()
  add_test(NAME Mpi.RanksReadingDifferentSpecsStopAtOnce
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/commands/mpi_different_specs_test.sh ${MPIEXEC_EXECUTABLE} $<TARGET_FILE:qsc-synth>)
  set_tests_properties(Mpi.RanksReadingDifferentSpecsStopAtOnce PROPERTIES
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1" TIMEOUT 120)
  # mpi_long_first_axis: about 38 MiB estimated in one process, 19 to 21 MiB per rank on four.
  add_test(NAME Mpi.MaxMemoryIsPerRank
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/commands/mpi_budget_test.sh ${MPIEXEC_EXECUTABLE} $<TARGET_FILE:qsc-synth>
                   ${CMAKE_CURRENT_SOURCE_DIR}/data/mpi_long_first_axis.json 30M 15M)
  set_tests_properties(Mpi.MaxMemoryIsPerRank PROPERTIES
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1" TIMEOUT 300)
elseif(QSC_WITH_MPI)
  # tools/setup installs Open MPI: without it the MPI tests fail instead of vanishing.
  add_test(NAME Mpi.DistributedSolveOn2Ranks COMMAND ${CMAKE_COMMAND} -E echo "MPI not found: apt-get install libopenmpi-dev openmpi-bin")
  set_tests_properties(Mpi.DistributedSolveOn2Ranks PROPERTIES WILL_FAIL TRUE)
endif()
