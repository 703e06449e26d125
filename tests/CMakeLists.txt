# Tests: cmocka executables per module (tests/test_<module>.c and, for the bigger modules,
# tests/test_<module>_<part>.c, each under 800 lines; helpers the parts share are in
# tests/<module>_util.h), registered with add_test.
# Data-dependent tests find ../shared/data through EF_SHARED_DATA and skip when it is absent.
get_filename_component(EF_SHARED_DATA_DEFAULT "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
set(EF_SHARED_DATA "${EF_SHARED_DATA_DEFAULT}" CACHE PATH "Real data for tests (../shared/data)")

# ef_test(NAME SOURCES file... LIBS lib... [TIMEOUT s] [LABELS l...] [GUI] [LOCK resource]):
# a cmocka executable and its ctest entry. GUI: compiled with EF_HAVE_GUI=1 when the annotator
# window is built (the test also runs its sessions); LOCK: a ctest RESOURCE_LOCK.
function(ef_test name)
  cmake_parse_arguments(T "GUI" "TIMEOUT;LOCK" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_compile_options(${name} PRIVATE ${EF_WARNINGS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    EF_SHARED_DATA="${EF_SHARED_DATA}" EF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    EF_BUILD_DIR="${PROJECT_BINARY_DIR}" EF_EMOFAP_BIN="$<TARGET_FILE:emofap>")
  target_link_libraries(${name} PRIVATE ${T_LIBS} PkgConfig::CMOCKA)
  add_test(NAME ${name} COMMAND ${name})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  # sanitizer builds run several times slower (and CI runs them after the plain build)
  if(EMOFAP_ENABLE_ASAN OR EMOFAP_ENABLE_UBSAN)
    math(EXPR T_TIMEOUT "${T_TIMEOUT} * 4")
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT}
    ENVIRONMENT "OPENCV_LOG_LEVEL=SILENT;EMOFAP_LOG=warn;EMOFAP_TEST_OUT=${PROJECT_BINARY_DIR}/test-output;LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan.supp:print_suppressions=0;UBSAN_OPTIONS=print_stacktrace=1")
  if(T_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}")
  endif()
  if(T_GUI AND TARGET ef_annotator)
    target_compile_definitions(${name} PRIVATE EF_HAVE_GUI=1)
  endif()
  if(T_LOCK)
    set_tests_properties(${name} PROPERTIES RESOURCE_LOCK ${T_LOCK})
  endif()
  add_dependencies(${name} emofap)
endfunction()

file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/test-output)

# plot, the trainer's simulator, eval, core's import
ef_test(test_plot SOURCES test_plot.c LIBS ef_plot)
ef_test(test_simulate SOURCES test_simulate.c LIBS ef_trainer ef_raters ef_core)
# raters (agreement, lag, fusion, checks, the agreement pipeline)
ef_test(test_raters SOURCES test_raters.c LIBS ef_raters)
ef_test(test_eval SOURCES test_eval.c LIBS ef_eval TIMEOUT 120)
ef_test(test_eval_judge SOURCES test_eval_judge.c LIBS ef_eval TIMEOUT 300)
ef_test(test_judge SOURCES test_judge.c LIBS ef_judge ef_adapters_cv)
ef_test(test_judge_find SOURCES test_judge_find.c LIBS ef_judge ef_synth ef_tracker ef_trainer ef_adapters_cv)
ef_test(test_import SOURCES test_import.c LIBS ef_core)
ef_test(test_image_png SOURCES test_image_png.c LIBS ef_core PkgConfig::PNG)

# core
foreach(t test_core test_core_formats test_core_landmarks test_core_corpus test_core_alloc)
  ef_test(${t} SOURCES ${t}.c LIBS ef_core ef_cliutil ef_plot)
endforeach()

# tracker
foreach(t test_tracker test_tracker_refine test_tracker_detect test_tracker_sequence)
  ef_test(${t} SOURCES ${t}.c LIBS ef_tracker TIMEOUT 600)
endforeach()
ef_test(test_tracker_turn SOURCES test_tracker_turn.c LIBS ef_tracker ef_fapgen)
ef_test(test_tracker_occlusion SOURCES test_tracker_occlusion.c LIBS ef_tracker)
ef_test(test_tracker_contrast SOURCES test_tracker_contrast.c LIBS ef_tracker)
ef_test(test_tracker_profile_costs SOURCES test_tracker_profile_costs.c LIBS ef_tracker)
ef_test(test_tracker_multistart SOURCES test_tracker_multistart.c LIBS ef_tracker)
ef_test(test_tracker_browpass SOURCES test_tracker_browpass.c LIBS ef_tracker)
ef_test(test_tracker_manual SOURCES test_tracker_manual.c LIBS ef_tracker)
ef_test(test_tracker_jawprior SOURCES test_tracker_jawprior.c LIBS ef_tracker)

# fapgen
foreach(t test_fapgen test_fapgen_fapmap test_fapgen_corpus)
  ef_test(${t} SOURCES ${t}.c LIBS ef_fapgen TIMEOUT 120)
endforeach()
# the map's training rows take fapgen's neutral (fapgen/neutral.h), and the held-out map by neutral
ef_test(test_fapgen_rows SOURCES test_fapgen_rows.c LIBS ef_fapgen TIMEOUT 300)

# trainer
# the N-best merge with and without its bound, against brute force (trainer/nbest.c)
ef_test(test_nbest SOURCES test_nbest.c LIBS ef_trainer)
foreach(t test_trainer test_trainer_em test_trainer_estep test_trainer_cli)
  ef_test(${t} SOURCES ${t}.c LIBS ef_trainer)
endforeach()
# the E-step's general path in blocks: the same bits as the whole, and brute force (trainer/estep.c)
ef_test(test_estep_blocked SOURCES test_estep_blocked.c LIBS ef_trainer)

# synth (estimation and rendering): one file each on ef_synth, in 300 s (ef_test's default); the
# parts of test_synth.c and test_render.c share tests/synth_util.h and tests/render_util.h
foreach(t test_synth test_synth_accumulate test_render test_render_cues test_render_squint test_render_widen
          test_render_eye_squint test_render_mouth_open test_render_disgust_folds test_render_mouth_bow test_segment test_render_skin_shape
          test_segment_run test_synth_mlpg test_synth_warp test_synth_cli test_render_appearance test_render_export
          test_render_look test_render_eyes test_render_mouth test_render_mouth_band test_render_folds test_render_tears
          test_render_squash test_render_grey)
  ef_test(${t} SOURCES ${t}.c LIBS ef_synth)
endforeach()
ef_test(test_render_eye_iris SOURCES test_render_eye_iris.c LIBS ef_synth TIMEOUT 900)
ef_test(test_render_eye_white SOURCES test_render_eye_white.c LIBS ef_synth TIMEOUT 600)
ef_test(test_render_lid_outline SOURCES test_render_lid_outline.c LIBS ef_synth TIMEOUT 600)

# Annotator tests: kernels, journal, player, `emofap agree`, and (with the GUI built, and
# xvfb-run + xdotool present) scripted GUI sessions under Xvfb.
# test_annotator (models, agree, the sequence lock), test_annotator_lmedit (landmark
# correction), test_annotator_gui (the scripted sessions).
foreach(t test_annotator test_annotator_lmedit test_annotator_gui)
  if(TARGET ef_annotator)
    # + ef_annotator: the shell's session (annotator/session.c, GL-free) for the headless lock test
    ef_test(${t} SOURCES ${t}.c LIBS ef_annotator ef_annotator_model ef_tracker TIMEOUT 300)
    target_compile_definitions(${t} PRIVATE EF_HAVE_GUI=1)
  else()
    ef_test(${t} SOURCES ${t}.c LIBS ef_annotator_model ef_tracker TIMEOUT 300)
  endif()
endforeach()
# The landmark-correction GUI session (import + track of a real clip, two app runs) is its own
# ctest entry on the same executable, so that each stays well under its timeout on a loaded
# machine; a resource lock keeps the two GUI runs from sharing the cores with each other (the
# trace session follows the mouse in step with playback and is load-sensitive).
get_test_property(test_annotator_gui ENVIRONMENT EF_ANNOT_ENV)
get_test_property(test_annotator_gui TIMEOUT EF_ANNOT_TIMEOUT)
set_tests_properties(test_annotator_gui PROPERTIES ENVIRONMENT "${EF_ANNOT_ENV};EF_TEST_SKIP=test_gui_landmarks,test_gui_agree_session")
add_test(NAME test_annotator_landmarks COMMAND test_annotator_gui)
set_tests_properties(test_annotator_landmarks PROPERTIES TIMEOUT ${EF_ANNOT_TIMEOUT}
  ENVIRONMENT "${EF_ANNOT_ENV};EF_TEST_FILTER=test_gui_landmarks" RESOURCE_LOCK emofap_gui)
# the agreement session (a 22-s sequence with three raters late by known lags, raters/)
add_test(NAME test_annotator_agree COMMAND test_annotator_gui)
set_tests_properties(test_annotator_agree PROPERTIES TIMEOUT ${EF_ANNOT_TIMEOUT}
  ENVIRONMENT "${EF_ANNOT_ENV};EF_TEST_FILTER=test_gui_agree_session" RESOURCE_LOCK emofap_gui)
set_tests_properties(test_annotator test_annotator_gui PROPERTIES RESOURCE_LOCK emofap_gui)
# The review mode's scripted sessions under Xvfb (the model's tests are test_review, below); its group
# setup makes the corpus as test_review's does: 200-230 s at load 13, over 300 s at load 15-17.
ef_test(test_review_gui SOURCES test_review_gui.c LIBS ef_annotator_model TIMEOUT 600 GUI LOCK emofap_gui)
# The review mode: its GL-free model headless (its sessions under Xvfb: test_review_gui, above).
ef_test(test_review SOURCES test_review.c LIBS ef_annotator_model TIMEOUT 300 GUI LOCK emofap_gui)
# The Feeltrace disc's word labels (inside the rim, no overlap) the trace and review modes draw.
ef_test(test_disc_labels SOURCES test_disc_labels.c LIBS ef_annotator_model)
# The neutral frame as the landmarks and review modes mark it (annotator/model/seqfaps.h), and a
# scripted review session marking it under Xvfb (tests/gui/review_neutral.sh).
ef_test(test_review_neutral SOURCES test_review_neutral.c LIBS ef_annotator_model TIMEOUT 300 GUI LOCK emofap_gui)

# CLI tests for import and info (they run the built emofap binary).
ef_test(test_cli SOURCES test_cli.c LIBS ef_core TIMEOUT 300)
ef_test(test_opt SOURCES test_opt.c LIBS ef_cliutil ef_core)

# Packaging and scale-out tests (shell scripts under tests/pkg/; they run the built emofap).
add_test(NAME test_install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pkg/test_install.sh
  ${PROJECT_BINARY_DIR} ${PROJECT_BINARY_DIR}/test-output/install)
add_test(NAME test_scale COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pkg/test_scale.sh
  $<TARGET_FILE:emofap> ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/test-output/scale)
# the Slurm recipe on a one-node cluster the test starts (munged, slurmctld, slurmd on localhost)
add_test(NAME test_slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pkg/test_slurm.sh
  $<TARGET_FILE:emofap> ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/test-output/slurm)
set_tests_properties(test_install test_scale test_slurm PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77
  ENVIRONMENT "OPENCV_LOG_LEVEL=SILENT;EMOFAP_LOG=warn")

# issue 15's mechanisms: fault injection shim, all-or-nothing commits, locks, caps, messages.
add_library(faultinject SHARED faultinject.c)
target_compile_options(faultinject PRIVATE ${EF_WARNINGS})
# the shim must not itself be instrumented (it is preloaded before the sanitizer runtime)
target_compile_options(faultinject PRIVATE -fno-sanitize=all)
target_link_options(faultinject PRIVATE -fno-sanitize=all)
target_link_libraries(faultinject PRIVATE ${CMAKE_DL_LIBS})

# built from the three core files it needs, not ef_core: without OpenImageIO and LAPACK a run
# starts in a few ms, and the tests start it a few hundred times
add_executable(reliability_tool reliability_tool.c
  ${PROJECT_SOURCE_DIR}/core/fsutil.c ${PROJECT_SOURCE_DIR}/core/txn.c ${PROJECT_SOURCE_DIR}/core/lock.c
  ${PROJECT_SOURCE_DIR}/core/owned.c)
target_compile_options(reliability_tool PRIVATE ${EF_WARNINGS})
target_include_directories(reliability_tool PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(reliability_tool PRIVATE ef_base)

add_executable(reliability_imgtool reliability_tool.c)
target_compile_definitions(reliability_imgtool PRIVATE EF_RT_IMAGE=1)
target_compile_options(reliability_imgtool PRIVATE ${EF_WARNINGS})
target_include_directories(reliability_imgtool PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(reliability_imgtool PRIVATE ef_core)

# test_reliability (commits, locks), test_reliability_files (removal, temporaries, caps,
# messages, leftovers), test_reliability_commands (the commands' commits), test_txn_staged
# (files written into a staging folder: in place, synced once by the commit)
foreach(t test_reliability test_reliability_files test_reliability_commands test_txn_staged)
  ef_test(${t} SOURCES ${t}.c LIBS ef_core ef_trainer TIMEOUT 900)
  target_compile_definitions(${t} PRIVATE
    EF_FAULTINJECT_LIB="$<TARGET_FILE:faultinject>" EF_RELIABILITY_TOOL="$<TARGET_FILE:reliability_tool>"
    EF_RELIABILITY_IMGTOOL="$<TARGET_FILE:reliability_imgtool>")
  add_dependencies(${t} faultinject reliability_tool reliability_imgtool)
endforeach()
# issue 26: files the user owns, links, stale state, messages; pairs, imports and a kill at
# every step of each writer
ef_test(test_ownership SOURCES test_ownership.c LIBS ef_core ef_annotator_model TIMEOUT 600)
if(TARGET ef_annotator) # the top bar's autosave state (annotator/session.c, GL-free)
  target_link_libraries(test_ownership PRIVATE ef_annotator)
  target_compile_definitions(test_ownership PRIVATE EF_HAVE_GUI=1)
endif()
target_compile_definitions(test_ownership PRIVATE EF_FAULTINJECT_LIB="$<TARGET_FILE:faultinject>")
add_dependencies(test_ownership faultinject)
ef_test(test_commits SOURCES test_commits.c LIBS ef_core TIMEOUT 1200)
target_compile_definitions(test_commits PRIVATE
  EF_FAULTINJECT_LIB="$<TARGET_FILE:faultinject>" EF_RELIABILITY_TOOL="$<TARGET_FILE:reliability_tool>")
add_dependencies(test_commits faultinject reliability_tool)

if(EMOFAP_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
