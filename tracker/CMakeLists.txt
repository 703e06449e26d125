# tracker module: ASM / Bayesian tangent shape model (docs/tracker.md).
ef_module(ef_tracker
  SOURCES shapemodel.c profile.c fit.c detect.c track.c train.c io.c sequence.c validator.c refine.c calibrate.c adapt.c corpus_track.c
  LIBS ef_core ef_adapters_cv Threads::Threads m)
# the vector window costs must be the scalar kernels' bits: no FMA contraction (tracker/profile.c)
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(profile.c PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
endif()
# dlib (optional): the reference backend of sequence tracking, the default face detector
if(TARGET ef_adapters_dlib)
  target_link_libraries(ef_tracker PUBLIC ef_adapters_dlib)
endif()
