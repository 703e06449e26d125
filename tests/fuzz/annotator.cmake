# annotator parsers
ef_fuzz(fuzz_session SOURCES fuzz_session.c LIBS ef_annotator_core)
