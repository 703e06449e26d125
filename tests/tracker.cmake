ef_test(test_tracker SOURCES test_tracker.c LIBS ef_tracker TIMEOUT 600)
