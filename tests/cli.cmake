# CLI tests for import and info (they run the built emofap binary).
ef_test(test_cli SOURCES test_cli.c LIBS ef_core TIMEOUT 300)
ef_test(test_opt SOURCES test_opt.c LIBS ef_cliutil ef_core)
