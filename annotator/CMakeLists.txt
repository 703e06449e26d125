# annotator: the pure parts (agreement kernel, trace recording, journal, player, browser
# status) build always (emofap agree needs them); the window (app.c + the ImGui adapter)
# only with EMOFAP_BUILD_GUI. Included from the top level when the GUI is on, and from
# cli/link_annotator.cmake otherwise.
ef_module(ef_annotator_core
  SOURCES agreement.c tracerec.c disc.c journal.c player.c browse.c
  LIBS ef_core Threads::Threads m)

if(EMOFAP_BUILD_GUI)
  # ef_adapters_gui (adapters/gui.cpp, the ImGui layer) is defined in adapters/CMakeLists.txt
  ef_module(ef_annotator SOURCES app.c LIBS ef_annotator_core ef_adapters_gui)
endif()
