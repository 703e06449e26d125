add_executable(measure_fapgen measure_fapgen.c)
target_compile_options(measure_fapgen PRIVATE ${EF_WARNINGS})
target_include_directories(measure_fapgen PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(measure_fapgen PRIVATE ef_fapgen)
