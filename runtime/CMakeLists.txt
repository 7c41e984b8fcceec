# The runtime: tables, quantizer, simulation and reports without the engine, one folder and one
# target per component (docs/architecture.md). Its components never use synth, CGAL or Boost.Graph.
include(QscComponent)
set(QSC_RUNTIME_COMPONENTS base tables quantizer simulation reports friction cascade)
foreach(component IN LISTS QSC_RUNTIME_COMPONENTS)
  add_subdirectory(${component})
endforeach()
qsc_library(runtime ${QSC_RUNTIME_COMPONENTS})

add_executable(qsc-run app/qsc_run.cpp)
target_link_libraries(qsc-run PRIVATE qsc::runtime CLI11::CLI11)
target_compile_definitions(qsc-run PRIVATE QSC_VERSION="${PROJECT_VERSION}" QSC_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
install(TARGETS qsc-run EXPORT qscTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
