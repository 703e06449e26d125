# tracker parsers
ef_fuzz(fuzz_tracker_model SOURCES fuzz_tracker_model.c LIBS ef_tracker)
ef_fuzz(fuzz_tracker_fit SOURCES fuzz_tracker_fit.c LIBS ef_tracker)
