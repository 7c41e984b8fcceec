# The dependency rules of docs/architecture.md, held by the build: a component's sources see only
# the headers of the components it uses, so an include of any other one does not compile. Each
# rule is checked both ways: the component's own header compiles with its include folders, and a
# header it may not use is not found.
function(qsc_include_rules target own_header)
  set(flags "-I$<JOIN:$<TARGET_PROPERTY:${target},INCLUDE_DIRECTORIES>,$<SEMICOLON>-I>")
  add_test(NAME Architecture.${target}.SeesItsOwnHeaders
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/include_check.sh compiles ${own_header} ${CMAKE_CXX_COMPILER} ${flags}
           COMMAND_EXPAND_LISTS)
  foreach(header IN LISTS ARGN)
    string(REGEX REPLACE "^qsc/([a-z]+)/([a-z_]+)/.*" "\\1_\\2" forbidden ${header})
    add_test(NAME Architecture.${target}.CannotInclude.${forbidden}
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/include_check.sh fails ${header} ${CMAKE_CXX_COMPILER} ${flags}
             COMMAND_EXPAND_LISTS)
  endforeach()
endfunction()

set(abstraction qsc/synth/abstraction/abstraction.hpp)
set(games qsc/synth/games/fixpoint.hpp)
set(memory qsc/synth/memory/window_abstraction.hpp)
set(certificate qsc/synth/certificate/certify.hpp)
set(pipeline qsc/synth/pipeline/synthesis.hpp)
set(distributed qsc/synth/distributed/distributed_fixpoint.hpp)
set(outputs qsc/synth/outputs/report.hpp)
set(model qsc/synth/model/spec.hpp)

# The certificate decides by its own method: never the abstraction, games or memory.
qsc_include_rules(qsc_synth_certificate ${certificate} ${abstraction} ${games} ${memory} ${pipeline} ${distributed} ${outputs})
# The theory is closed form: never the games (nor what they are played on).
qsc_include_rules(qsc_synth_theory qsc/synth/theory/theory.hpp ${games} ${abstraction} ${memory} ${certificate})
# Data flows one way: no component uses one downstream of it.
qsc_include_rules(qsc_synth_model ${model} qsc/synth/ranks/rank_exchange.hpp ${abstraction} ${certificate})
qsc_include_rules(qsc_synth_ranks qsc/synth/ranks/slab_partition.hpp ${abstraction} ${certificate})
qsc_include_rules(qsc_synth_abstraction ${abstraction} ${games} ${certificate})
qsc_include_rules(qsc_synth_games ${games} ${memory} ${certificate})
qsc_include_rules(qsc_synth_memory ${memory} ${certificate} ${pipeline})
qsc_include_rules(qsc_synth_pipeline ${pipeline} ${distributed} ${outputs})
qsc_include_rules(qsc_synth_distributed qsc/synth/distributed/distributed_synthesis.hpp ${outputs})
qsc_include_rules(qsc_synth_outputs ${outputs} ${distributed})
# The runtime never uses the engine.
qsc_include_rules(qsc_runtime_base qsc/runtime/base/atomic_write.hpp ${model} qsc/runtime/tables/table.hpp)
qsc_include_rules(qsc_runtime_tables qsc/runtime/tables/memory_table.hpp ${model} qsc/runtime/simulation/system.hpp)
qsc_include_rules(qsc_runtime_quantizer qsc/runtime/quantizer/quantizer.hpp ${model})
qsc_include_rules(qsc_runtime_simulation qsc/runtime/simulation/closed_loop.hpp ${model} qsc/runtime/reports/svg.hpp)
qsc_include_rules(qsc_runtime_reports qsc/runtime/reports/report_page.hpp ${model} qsc/runtime/friction/testbed.hpp)
qsc_include_rules(qsc_runtime_friction qsc/runtime/friction/testbed.hpp ${model} qsc/runtime/cascade/cascade.hpp)
qsc_include_rules(qsc_runtime_cascade qsc/runtime/cascade/cascade.hpp ${model} ${certificate})
add_test(NAME Architecture.CgalAndBoostOnlyInTheCertificate
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/library_use_check.sh ${PROJECT_SOURCE_DIR})
