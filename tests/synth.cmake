ef_test(test_synth SOURCES test_synth.c LIBS ef_synth TIMEOUT 120)
