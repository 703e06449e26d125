add_executable(bench_synth bench_synth.c)
target_compile_options(bench_synth PRIVATE ${EF_WARNINGS})
target_include_directories(bench_synth PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_synth PRIVATE ef_synth)
