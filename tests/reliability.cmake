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
  ${PROJECT_SOURCE_DIR}/core/fsutil.c ${PROJECT_SOURCE_DIR}/core/txn.c ${PROJECT_SOURCE_DIR}/core/lock.c)
target_compile_options(reliability_tool PRIVATE ${EF_WARNINGS})
target_include_directories(reliability_tool PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(reliability_tool PRIVATE ef_base)

add_executable(reliability_imgtool reliability_tool.c)
target_compile_definitions(reliability_imgtool PRIVATE EF_RT_IMAGE=1)
target_compile_options(reliability_imgtool PRIVATE ${EF_WARNINGS})
target_include_directories(reliability_imgtool PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(reliability_imgtool PRIVATE ef_core)

ef_test(test_reliability SOURCES test_reliability.c LIBS ef_core ef_trainer)
target_compile_definitions(test_reliability PRIVATE
  EF_FAULTINJECT_LIB="$<TARGET_FILE:faultinject>" EF_RELIABILITY_TOOL="$<TARGET_FILE:reliability_tool>"
  EF_RELIABILITY_IMGTOOL="$<TARGET_FILE:reliability_imgtool>")
add_dependencies(test_reliability faultinject reliability_tool reliability_imgtool)
