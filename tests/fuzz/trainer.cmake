# trainer: the SS_DBN model-file parser.
ef_fuzz(fuzz_ssdbn SOURCES fuzz_ssdbn.c LIBS ef_trainer)
