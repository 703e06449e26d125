# trainer: the SS_DBN model-file parser.
ef_fuzz(fuzz_ssdbn SOURCES fuzz_ssdbn.c LIBS ef_trainer)
# trainer: the accumulator-file parser (and the M-step on what it accepts).
ef_fuzz(fuzz_ssdbn_acc SOURCES fuzz_ssdbn_acc.c LIBS ef_trainer)
