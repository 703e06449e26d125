# ef_base: what the adapters need from core (errors, logging, allocation). ef_core: the rest.
ef_module(ef_base SOURCES error.c log.c alloc.c
  caps.c tmpname.c
  LIBS Threads::Threads)
ef_module(ef_core
  SOURCES
    fsutil.c textio.c shape.c linalg.c image.c points.c pts.c
    obs.c fap.c trace.c corpus.c tem.c ck.c stats.c import.c import_stage.c fapobs.c
    datadir.c lock.c txn.c leftovers.c owned.c lmflags.c suggest.c
  LIBS ef_base PkgConfig::LAPACKE m)
# core's sources include no adapter: images are read through the EfImageIO interface
# (core/image.h). The OpenImageIO backend is linked as core's default so every program can
# read images; it registers itself (adapters/oiio_register.c). A program that reads no image
# sets its property EF_NO_IMAGE_BACKEND to ON and starts without OpenImageIO (the emofap
# command, cli/CMakeLists.txt); ef_image_read then fails with "no image backend".
target_link_libraries(ef_core INTERFACE "$<$<NOT:$<BOOL:$<TARGET_PROPERTY:EF_NO_IMAGE_BACKEND>>>:ef_adapters_oiio>")
# the data folder's last fallback for builds run from the build tree (core/datadir.h)
set_source_files_properties(datadir.c PROPERTIES COMPILE_DEFINITIONS EF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
