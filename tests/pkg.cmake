# Packaging and scale-out tests (shell scripts under tests/pkg/; they run the built emofap).
add_test(NAME test_install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pkg/test_install.sh
  ${PROJECT_BINARY_DIR} ${PROJECT_BINARY_DIR}/test-output/install)
add_test(NAME test_scale COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pkg/test_scale.sh
  $<TARGET_FILE:emofap> ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/test-output/scale)
set_tests_properties(test_install test_scale PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77
  ENVIRONMENT "OPENCV_LOG_LEVEL=SILENT;EMOFAP_LOG=warn")
