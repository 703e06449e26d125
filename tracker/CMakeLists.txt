# tracker module: ASM / Bayesian tangent shape model (docs/tracker.md).
ef_module(ef_tracker
  SOURCES shapemodel.c profile.c fit.c train.c io.c
  LIBS ef_core ef_adapters_cv m)
