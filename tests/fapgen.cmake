ef_test(test_fapgen SOURCES test_fapgen.c LIBS ef_fapgen TIMEOUT 120)
