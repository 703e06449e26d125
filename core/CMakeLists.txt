# ef_base: what the adapters need from core (errors, logging, allocation). ef_core: the rest.
ef_module(ef_base SOURCES error.c log.c alloc.c LIBS Threads::Threads)
ef_module(ef_core
  SOURCES
    fsutil.c textio.c shape.c linalg.c image.c pts.c
    obs.c fap.c trace.c corpus.c tem.c ck.c
    datadir.c
  LIBS ef_base ef_adapters_oiio PkgConfig::LAPACKE m)
# the data folder's last fallback for builds run from the build tree (core/datadir.h)
set_source_files_properties(datadir.c PROPERTIES COMPILE_DEFINITIONS EF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
