# ef_base: what the adapters need from core (errors, logging, allocation). ef_core: the rest.
ef_module(ef_base SOURCES error.c log.c alloc.c
  caps.c
  LIBS Threads::Threads)
ef_module(ef_core
  SOURCES
    fsutil.c textio.c shape.c linalg.c image.c pts.c
    obs.c fap.c trace.c corpus.c tem.c ck.c
    lock.c txn.c
  LIBS ef_base ef_adapters_oiio PkgConfig::LAPACKE m)
