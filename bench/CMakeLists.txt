# Benchmarks: print ratios against peers measured in the same run. Not part of ctest.
include(${CMAKE_CURRENT_SOURCE_DIR}/tracker.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/fapgen.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/trainer.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/synth.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/annotator.cmake OPTIONAL)
