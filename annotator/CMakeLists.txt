# annotator: the pure parts (trace recording, journal, player, browser
# status) build always (tested headless); the window (app.c + the ImGui adapter)
# only with EMOFAP_BUILD_GUI.
ef_module(ef_annotator_core
  SOURCES tracerec.c disc.c journal.c player.c browse.c lmedit.c
  LIBS ef_core ef_tracker Threads::Threads m)
# the review mode's GL-free model (synthesis, rendering, export): tested headless
ef_module(ef_annotator_review SOURCES review.c review_export.c render_ahead.c review_judge.c LIBS ef_annotator_core ef_synth ef_judge Threads::Threads m)

if(EMOFAP_BUILD_GUI)
  # ef_adapters_gui (adapters/gui.cpp, the ImGui layer) is defined in adapters/CMakeLists.txt
  ef_module(ef_annotator SOURCES app.c session.c frameview.c mode_browse.c mode_trace.c mode_agree.c mode_landmarks.c mode_review.c LIBS ef_annotator_core ef_annotator_review ef_fapgen ef_raters ef_adapters_gui)
endif()
