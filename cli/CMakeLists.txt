# ef_cliutil: helpers shared by the subcommands (and their tests): messages, options.
ef_module(ef_cliutil SOURCES cli.c opt.c LIBS ef_core ef_raters)
target_compile_definitions(ef_cliutil PRIVATE EF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# ef_cli_check_dlib answers for this build: it needs dlib's definition (not its library)
if(TARGET ef_adapters_dlib)
  target_compile_definitions(ef_cliutil PRIVATE EF_HAVE_DLIB=1)
endif()

# The command, as two executables (docs/architecture.md, "Start-up"): emofap-full runs every
# command; emofap runs those that touch no image, video or window (their files below) and
# execs emofap-full for the others, so that it starts without loading OpenCV, OpenImageIO,
# dlib or the GUI libraries (~270 shared libraries, 0.35 s CPU per run).
set(EF_CLI_LIGHT_SOURCES main.c
  cmd_info.c cmd_fapgen.c cmd_fapmap.c cmd_train.c cmd_score.c cmd_synth.c cmd_agree.c cmd_simulate.c)
set(EF_CLI_LIGHT_LIBS ef_cliutil ef_plot ef_trainer ef_synth ef_fapgen ef_core
  PkgConfig::CAIRO                 # score's confusion figure
  ef_raters)                       # agree
add_executable(emofap-full ${EF_CLI_LIGHT_SOURCES}
  cmd_import.c cmd_train_tracker.c cmd_detect.c cmd_track.c cmd_track_adapt.c
  cmd_render.c cmd_eval.c cmd_judge.c cmd_gui.c)
add_executable(emofap ${EF_CLI_LIGHT_SOURCES})
foreach(exe emofap emofap-full)
  target_compile_options(${exe} PRIVATE ${EF_WARNINGS})
  target_compile_definitions(${exe} PRIVATE EMOFAP_VERSION="${PROJECT_VERSION}" EF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(${exe} PRIVATE ${PROJECT_SOURCE_DIR})
endforeach()
# the light binary: no image backend (core/CMakeLists.txt), and only the shared libraries its
# code calls (ef_synth brings OpenCV onto the link line; --as-needed drops what nothing
# calls). test_cli checks its DT_NEEDED list.
target_compile_definitions(emofap PRIVATE EF_CLI_LIGHT=1)
set_target_properties(emofap PROPERTIES EF_NO_IMAGE_BACKEND ON)
target_link_options(emofap PRIVATE -Wl,--as-needed)
target_link_libraries(emofap PRIVATE ${EF_CLI_LIGHT_LIBS})
add_dependencies(emofap emofap-full)
# each module's commands link its library (static link order: users before what they use)
target_link_libraries(emofap-full PRIVATE ef_cliutil ef_eval ef_plot ef_trainer ef_core
  ef_judge                         # judge (and eval --judge)
  ef_adapters_cv ef_adapters_oiio  # core: import, info, frames and video
  ef_tracker                       # train-tracker, detect, track
  ef_fapgen                        # fapgen, fapmap
  ef_synth PkgConfig::CAIRO        # synth, render (cairo for render's curves), eval
  ef_raters)                       # agree
# dlib backend of the tracker's commands when dlib is found
if(TARGET ef_adapters_dlib)
  target_link_libraries(emofap-full PRIVATE ef_adapters_dlib)
endif()
# emofap gui only with EMOFAP_BUILD_GUI; otherwise cmd_gui.c compiles to a "built without the
# GUI" message
if(TARGET ef_annotator)
  target_link_libraries(emofap-full PRIVATE ef_annotator)
  target_compile_definitions(emofap-full PRIVATE EF_HAVE_GUI=1)
endif()
