# synth module: ML FAP estimation (Eq. 6, N-best / posterior / MLPG), online mode, rendering,
# evaluation metrics.
ef_module(ef_synth
  SOURCES
    mlpg.c synth.c online.c render.c models.c
  LIBS ef_core ef_trainer ef_fapgen ef_adapters_cv)
