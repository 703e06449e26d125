# synth's commands (synth, render, eval): the synth module, and cairo for render's curves.
target_link_libraries(emofap PRIVATE ef_synth PkgConfig::CAIRO)
