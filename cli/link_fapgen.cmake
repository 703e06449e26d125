target_link_libraries(emofap PRIVATE ef_fapgen)
