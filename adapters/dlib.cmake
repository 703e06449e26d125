# dlib adapter (reference landmarker; optional). Included from adapters/CMakeLists.txt; built
# only when find_package(dlib) succeeded in the top-level CMakeLists.txt.
if(dlib_FOUND)
  add_library(ef_adapters_dlib STATIC ${CMAKE_CURRENT_LIST_DIR}/dlib.cpp)
  target_include_directories(ef_adapters_dlib PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_options(ef_adapters_dlib PRIVATE ${EF_WARNINGS})
  target_compile_definitions(ef_adapters_dlib PUBLIC EF_HAVE_DLIB=1)
  target_link_libraries(ef_adapters_dlib PUBLIC ef_base dlib::dlib)
endif()
