# Tests: one cmocka executable per module (tests/test_<module>.c), registered with add_test.
# Data-dependent tests find ../shared/data through EF_SHARED_DATA and skip when it is absent.
get_filename_component(EF_SHARED_DATA_DEFAULT "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
set(EF_SHARED_DATA "${EF_SHARED_DATA_DEFAULT}" CACHE PATH "Real data for tests (../shared/data)")

function(ef_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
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
  add_dependencies(${name} emofap)
endfunction()

file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/test-output)

ef_test(test_plot SOURCES test_plot.c LIBS ef_plot)
ef_test(test_simulate SOURCES test_simulate.c LIBS ef_trainer ef_core)
ef_test(test_eval SOURCES test_eval.c LIBS ef_eval TIMEOUT 120)
ef_test(test_import SOURCES test_import.c LIBS ef_core)
include(${CMAKE_CURRENT_SOURCE_DIR}/core.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/tracker.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/fapgen.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/trainer.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/synth.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/annotator.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/cli.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/pkg.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/reliability.cmake)

if(EMOFAP_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
