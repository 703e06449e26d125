# ef_cliutil: helpers shared by the subcommands (and their tests): messages, options.
ef_module(ef_cliutil SOURCES cli.c opt.c LIBS ef_core ef_plot)
target_compile_definitions(ef_cliutil PRIVATE EF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The emofap command. One file per subcommand.
add_executable(emofap
  main.c
  cmd_import.c cmd_info.c
  cmd_train_tracker.c cmd_detect.c cmd_track.c cmd_track_adapt.c
  cmd_fapgen.c cmd_fapmap.c
  cmd_train.c cmd_score.c
  cmd_synth.c cmd_render.c cmd_eval.c
  cmd_agree.c cmd_gui.c cmd_simulate.c)
target_compile_options(emofap PRIVATE ${EF_WARNINGS})
target_compile_definitions(emofap PRIVATE EMOFAP_VERSION="${PROJECT_VERSION}" EF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(emofap PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(emofap PRIVATE ef_cliutil ef_eval ef_plot ef_trainer ef_core)
# Module owners add their libraries here, e.g.  target_link_libraries(emofap PRIVATE ef_trainer)
include(${CMAKE_CURRENT_SOURCE_DIR}/link_core.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/link_tracker.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/link_fapgen.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/link_trainer.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/link_synth.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/link_annotator.cmake)
