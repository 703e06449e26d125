ef_test(test_synth SOURCES test_synth.c LIBS ef_synth TIMEOUT 300)
ef_test(test_render SOURCES test_render.c LIBS ef_synth TIMEOUT 120)
