# bench_trainer: EM iteration cost of the SS_DBN trainer (not part of ctest).
add_executable(bench_trainer bench_trainer.c)
target_compile_options(bench_trainer PRIVATE ${EF_WARNINGS})
target_include_directories(bench_trainer PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_trainer PRIVATE ef_trainer)
