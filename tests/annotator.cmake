# Annotator tests: kernels, journal, player, `emofap agree`, and (with the GUI built, and
# xvfb-run + xdotool present) scripted GUI sessions under Xvfb.
if(TARGET ef_annotator)
  ef_test(test_annotator SOURCES test_annotator.c LIBS ef_annotator_core ef_tracker TIMEOUT 300)
  target_compile_definitions(test_annotator PRIVATE EF_HAVE_GUI=1)
else()
  ef_test(test_annotator SOURCES test_annotator.c LIBS ef_annotator_core ef_tracker TIMEOUT 300)
endif()
# The review mode: its GL-free model headless, and (GUI built) a scripted session under Xvfb.
if(TARGET ef_annotator_review)
  ef_test(test_review SOURCES test_review.c LIBS ef_annotator_review TIMEOUT 300)
  if(TARGET ef_annotator)
    target_compile_definitions(test_review PRIVATE EF_HAVE_GUI=1)
  endif()
endif()
