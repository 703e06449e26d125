ef_test(test_trainer SOURCES test_trainer.c LIBS ef_trainer)
