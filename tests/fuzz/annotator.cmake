# annotator parsers
ef_fuzz(fuzz_session SOURCES fuzz_session.c LIBS ef_annotator_core)
ef_fuzz(fuzz_lmflags SOURCES fuzz_lmflags.c LIBS ef_annotator_core)
