# The annotator's commands: emofap agree (always) and emofap gui (only with EMOFAP_BUILD_GUI;
# otherwise cmd_gui.c compiles to a "built without the GUI" message).
if(NOT TARGET ef_annotator_core)
  add_subdirectory(${PROJECT_SOURCE_DIR}/annotator ${PROJECT_BINARY_DIR}/annotator)
endif()
target_link_libraries(emofap PRIVATE ef_annotator_core)
if(TARGET ef_annotator)
  target_link_libraries(emofap PRIVATE ef_annotator)
  target_compile_definitions(emofap PRIVATE EF_HAVE_GUI=1)
endif()
