ef_fuzz(fuzz_fapmap SOURCES fuzz_fapmap.c LIBS ef_fapgen)
