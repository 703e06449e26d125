# bench_annotator: trace-mode playback frame times under Xvfb (docs/annotator.md).
if(TARGET ef_annotator)
  add_executable(bench_annotator ${CMAKE_CURRENT_SOURCE_DIR}/bench_annotator.c)
  target_compile_options(bench_annotator PRIVATE ${EF_WARNINGS})
  target_include_directories(bench_annotator PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(bench_annotator PRIVATE EF_EMOFAP_BIN="$<TARGET_FILE:emofap>")
  target_link_libraries(bench_annotator PRIVATE ef_core)
  add_dependencies(bench_annotator emofap)
endif()
