add_executable(synthesize_in_code synthesize_in_code/main.cpp)
target_link_libraries(synthesize_in_code PRIVATE qsc::synth)
