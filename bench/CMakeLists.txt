# Benchmarks: print ratios against peers measured in the same run. Not part of ctest.
include(${CMAKE_CURRENT_SOURCE_DIR}/tracker.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/fapgen.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/trainer.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/synth.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/annotator.cmake)
