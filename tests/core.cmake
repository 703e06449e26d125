ef_test(test_core SOURCES test_core.c LIBS ef_core ef_cliutil)
