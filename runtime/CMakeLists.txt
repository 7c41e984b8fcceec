add_library(qsc_runtime
  src/rational.cpp
  src/json_tree.cpp
  src/quantizer.cpp
  src/atomic_write.cpp
  src/interruption.cpp
  src/svg.cpp
  src/system.cpp
  src/closed_loop.cpp
  src/report_page.cpp
  src/simulation_report.cpp
  src/table.cpp
  src/table_binary.cpp
  src/memory_table.cpp
  src/memory_table_binary.cpp
  src/qsct_format.cpp
  src/progress.cpp
  src/friction/models.cpp
  src/friction/tracking.cpp
  src/friction/plant.cpp
  src/friction/experiment.cpp
  src/friction/testbed.cpp
  src/cascade/symbol_reference.cpp
  src/cascade/cascade.cpp
  src/cascade/cascade_report.cpp)
add_library(qsc::runtime ALIAS qsc_runtime)
set_target_properties(qsc_runtime PROPERTIES EXPORT_NAME runtime)
target_compile_features(qsc_runtime PUBLIC cxx_std_20)
target_include_directories(qsc_runtime PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(qsc_runtime PUBLIC Eigen3::Eigen PkgConfig::GMPXX PRIVATE nlohmann_json::nlohmann_json)
target_compile_options(qsc_runtime PRIVATE -Wall -Wextra)

install(TARGETS qsc_runtime EXPORT qscTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

add_executable(qsc-run app/qsc_run.cpp)
target_link_libraries(qsc-run PRIVATE qsc::runtime CLI11::CLI11)
install(TARGETS qsc-run EXPORT qscTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
