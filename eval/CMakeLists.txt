# eval module: evaluation of synthesis (metrics, recognition, the HTML report).
ef_module(ef_eval SOURCES eval.c report.c judge_eval.c LIBS ef_core ef_raters ef_trainer ef_synth ef_plot ef_judge m)

# the expression judge (judge.h): its own library so that the CLI and the GUI link it without
# the rest of eval. The forward pass is compiled twice: plainly, and for AVX2+FMA on x86-64
# (picked at run time when the CPU has both); both at -O3 so the tiles vectorize.
set(EF_JUDGE_SOURCES judge.c judge_manifest.c judge_crop.c judge_kernels_generic.c)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  list(APPEND EF_JUDGE_SOURCES judge_kernels_avx2.c)
  set_source_files_properties(judge_kernels_avx2.c PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-ffp-contract=fast")
  set(EF_JUDGE_AVX2 ON)
endif()
ef_module(ef_judge SOURCES ${EF_JUDGE_SOURCES} LIBS ef_core m)
if(EF_JUDGE_AVX2)
  target_compile_definitions(ef_judge PRIVATE EF_JUDGE_HAVE_AVX2=1)
endif()
if(NOT CMAKE_BUILD_TYPE STREQUAL "Debug")
  set_property(SOURCE judge_kernels_generic.c judge_kernels_avx2.c APPEND PROPERTY COMPILE_OPTIONS -O3)
endif()
