# annotator: the pure parts (agreement kernel, trace recording, journal, player, browser
# status) build always (emofap agree needs them); the window (app.c + the ImGui adapter)
# only with EMOFAP_BUILD_GUI. Included from the top level when the GUI is on, and from
# cli/link_annotator.cmake otherwise.
ef_module(ef_annotator_core
  SOURCES agreement.c tracerec.c disc.c journal.c player.c browse.c lmedit.c
  LIBS ef_core ef_tracker Threads::Threads m)
# the review mode's GL-free model (synthesis, rendering, export): tested headless
ef_module(ef_annotator_review SOURCES review.c LIBS ef_annotator_core ef_synth Threads::Threads m)

if(EMOFAP_BUILD_GUI)
  # adapters/gui.cpp: the only C++ of the GUI, a thin extern "C" layer over Dear ImGui.
  add_library(ef_adapters_gui STATIC ${PROJECT_SOURCE_DIR}/adapters/gui.cpp)
  target_include_directories(ef_adapters_gui PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_options(ef_adapters_gui PRIVATE ${EF_WARNINGS})
  target_link_libraries(ef_adapters_gui PUBLIC ef_base PkgConfig::IMGUI PkgConfig::GLFW OpenGL::GL ${CMAKE_DL_LIBS})

  ef_module(ef_annotator SOURCES app.c session.c frameview.c mode_browse.c mode_trace.c mode_agree.c mode_landmarks.c mode_review.c LIBS ef_annotator_core ef_annotator_review ef_fapgen ef_adapters_gui)
endif()
