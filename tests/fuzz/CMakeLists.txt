# libFuzzer targets, one per parser. Built only with -DEMOFAP_BUILD_FUZZERS=ON and clang.
# Libraries are built with -fsanitize=fuzzer-no-link,address,undefined from the top level.
add_custom_target(fuzzers)
function(ef_fuzz name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  add_dependencies(fuzzers ${name})
endfunction()

# core parsers
ef_fuzz(fuzz_pts SOURCES fuzz_pts.c LIBS ef_core)
ef_fuzz(fuzz_obs SOURCES fuzz_obs.c LIBS ef_core)
ef_fuzz(fuzz_fap SOURCES fuzz_fap.c LIBS ef_core)
ef_fuzz(fuzz_trace SOURCES fuzz_trace.c LIBS ef_core)
ef_fuzz(fuzz_carma SOURCES fuzz_carma.c LIBS ef_core)
ef_fuzz(fuzz_corpus SOURCES fuzz_corpus.c LIBS ef_core)
ef_fuzz(fuzz_tem SOURCES fuzz_tem.c LIBS ef_core)
ef_fuzz(fuzz_ck_landmarks SOURCES fuzz_ck_landmarks.c LIBS ef_core)
ef_fuzz(fuzz_ck_emotion SOURCES fuzz_ck_emotion.c LIBS ef_core)

# the other modules register their own targets (plain includes: a missing fragment is an
# error, never a silently dropped fuzz target; synth has no parser of its own)
include(${CMAKE_CURRENT_SOURCE_DIR}/tracker.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/fapgen.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/trainer.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/annotator.cmake)
