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

ef_fuzz(fuzz_pts SOURCES fuzz_pts.c LIBS ef_core)
include(${CMAKE_CURRENT_SOURCE_DIR}/more.cmake OPTIONAL)
