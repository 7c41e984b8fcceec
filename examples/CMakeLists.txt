add_executable(synthesize_in_code synthesize_in_code/main.cpp)
target_link_libraries(synthesize_in_code PRIVATE qsc::synth)

# embedded_lookup: the generated header of specs/canon_unstable.json, compiled as plain C99 (no libm).
set(QSC_EMBEDDED_DIR ${CMAKE_CURRENT_BINARY_DIR}/embedded_lookup_table)
add_custom_command(
  OUTPUT ${QSC_EMBEDDED_DIR}/controller.h
  COMMAND qsc-synth synth ${PROJECT_SOURCE_DIR}/specs/canon_unstable.json -o ${QSC_EMBEDDED_DIR} --no-certify
  DEPENDS qsc-synth ${PROJECT_SOURCE_DIR}/specs/canon_unstable.json
  COMMENT "Generating controller.h for embedded_lookup")
add_executable(embedded_lookup embedded_lookup/main.c ${QSC_EMBEDDED_DIR}/controller.h)
set_target_properties(embedded_lookup PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_include_directories(embedded_lookup PRIVATE ${QSC_EMBEDDED_DIR})
target_compile_options(embedded_lookup PRIVATE -Wall -Wextra -Werror -pedantic)
