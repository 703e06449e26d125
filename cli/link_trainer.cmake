# trainer's commands (train, score): the SS_DBN module.
target_link_libraries(emofap PRIVATE ef_trainer)
