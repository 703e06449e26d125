# One thin extern "C" file per library; each is its own static library so that a binary links
# only the C++ libraries it uses (valgrind cannot run binaries linked with OIIO).
add_library(ef_adapters_oiio STATIC oiio.cpp)
target_include_directories(ef_adapters_oiio PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(ef_adapters_oiio PRIVATE ${EF_WARNINGS})
target_link_libraries(ef_adapters_oiio PUBLIC ef_base PkgConfig::OIIO)

add_library(ef_adapters_cv STATIC cv.cpp)
target_include_directories(ef_adapters_cv PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(ef_adapters_cv PRIVATE ${EF_WARNINGS})
target_link_libraries(ef_adapters_cv PUBLIC ef_base PkgConfig::OPENCV)
include(${CMAKE_CURRENT_SOURCE_DIR}/dlib.cmake)
