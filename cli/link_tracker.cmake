# The tracker's commands (train-tracker, detect, track); dlib backend when dlib is found.
if(NOT TARGET ef_adapters_dlib)
  include(${PROJECT_SOURCE_DIR}/adapters/dlib.cmake)
endif()
target_link_libraries(emofap PRIVATE ef_tracker)
if(TARGET ef_adapters_dlib)
  target_link_libraries(emofap PRIVATE ef_adapters_dlib)
endif()
