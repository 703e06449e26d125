# trainer module: the SS_DBN model (storage + file), inference kernels, EM training.
ef_module(ef_trainer
  SOURCES
    ssdbn.c infer.c train.c
  LIBS ef_core Threads::Threads m)
