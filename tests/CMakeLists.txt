# Every tests/<module>/<name>_test.cc becomes the executable <module>_<name>_test, linked against
# everything (test binaries are small; one rule keeps new tests free of CMake edits).
include(GoogleTest)
file(GLOB_RECURSE test_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
file(GLOB support_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cc)
add_library(facefit_test_support STATIC ${support_srcs})
target_include_directories(facefit_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(facefit_test_support PUBLIC facefit_pipeline GTest::gtest_main)
target_compile_definitions(facefit_test_support PRIVATE
  FACEFIT_SHARED_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data"
  FACEFIT_BINARY="$<TARGET_FILE:facefit>")
add_dependencies(facefit_test_support facefit)
foreach(src ${test_srcs})
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${src})
  string(REGEX REPLACE "\\.cc$" "" name ${rel})
  string(REPLACE "/" "_" name ${name})
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE ${FACEFIT_WARNINGS})
  target_link_libraries(${name} PRIVATE facefit_test_support)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endforeach()
