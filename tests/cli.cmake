# CLI tests for import and info (they run the built emofap binary).
ef_test(test_cli SOURCES test_cli.c LIBS ef_core TIMEOUT 300)
