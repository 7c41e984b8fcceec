# qsc_component(LIBRARY COMPONENT SOURCES file... [USES target...] [PRIVATE target...])
#
# One component of a library (synth or runtime): the static library qsc_<LIBRARY>_<COMPONENT>
# (qsc::<LIBRARY>_<COMPONENT>) of the sources in its folder, whose public headers are
# <folder>/include/qsc/<LIBRARY>/<COMPONENT>/. USES names the components (and external targets)
# its public headers need; PRIVATE those its sources alone need. Only the include folders of these
# and of what they use in turn are on its include path, so an include of any other component fails
# to compile.
function(qsc_component library component)
  cmake_parse_arguments(PARSE_ARGV 2 arg "" "" "SOURCES;USES;PRIVATE")
  set(target qsc_${library}_${component})
  add_library(${target} STATIC ${arg_SOURCES})
  add_library(qsc::${library}_${component} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${library}_${component})
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} PUBLIC ${arg_USES} PRIVATE ${arg_PRIVATE})
  target_compile_options(${target} PRIVATE -Wall -Wextra)
  install(TARGETS ${target} EXPORT qscTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

# qsc_library(LIBRARY COMPONENT...): qsc_<LIBRARY> (qsc::<LIBRARY>), every component at once.
function(qsc_library library)
  add_library(qsc_${library} INTERFACE)
  add_library(qsc::${library} ALIAS qsc_${library})
  set_target_properties(qsc_${library} PROPERTIES EXPORT_NAME ${library})
  foreach(component IN LISTS ARGN)
    target_link_libraries(qsc_${library} INTERFACE qsc::${library}_${component})
  endforeach()
  install(TARGETS qsc_${library} EXPORT qscTargets)
endfunction()
