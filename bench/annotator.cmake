# bench_annotator: trace- and landmarks-mode frame times under Xvfb, pinned refit (docs/annotator.md).
if(TARGET ef_annotator)
  add_executable(bench_annotator ${CMAKE_CURRENT_SOURCE_DIR}/bench_annotator.c)
  target_compile_options(bench_annotator PRIVATE ${EF_WARNINGS})
  target_include_directories(bench_annotator PRIVATE ${PROJECT_SOURCE_DIR})
  get_filename_component(EF_BENCH_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
  target_compile_definitions(bench_annotator PRIVATE EF_EMOFAP_BIN="$<TARGET_FILE:emofap>"
    EF_SHARED_DATA="${EF_BENCH_SHARED_DATA}" EF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(bench_annotator PRIVATE ef_core ef_annotator_core ef_tracker m)
  add_dependencies(bench_annotator emofap)
endif()
