# Every tests/<dir>/<name>_test.cc becomes the executable <dir>_<name>_test (no CMake edit needed).
# It links the library of the module it mirrors, so a test builds as soon as its module does.
include(GoogleTest)
file(GLOB_RECURSE test_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
file(GLOB support_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cc)
add_library(facefit_test_support STATIC ${support_srcs})
target_include_directories(facefit_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(facefit_test_support PUBLIC facefit_mesh GTest::gtest_main)
target_compile_definitions(facefit_test_support PRIVATE
  FACEFIT_SHARED_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data"
  FACEFIT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  FACEFIT_BINARY="$<TARGET_FILE:facefit>")

set(facefit_test_lib_util facefit_util)
set(facefit_test_lib_mesh facefit_mesh)
set(facefit_test_lib_geometry facefit_geometry)
set(facefit_test_lib_io facefit_io)
set(facefit_test_lib_correspond facefit_correspond)
set(facefit_test_lib_synth facefit_synth)
set(facefit_test_lib_render facefit_render)
set(facefit_test_lib_solvers_closed_form facefit_solvers_closed_form)
set(facefit_test_lib_solvers_ceres facefit_solvers_ceres facefit_solvers_closed_form)
set(facefit_test_lib_solvers facefit_solvers_ceres facefit_solvers_closed_form)
set(facefit_test_lib_pipeline facefit_pipeline)
set(facefit_test_lib_apps facefit_pipeline)

foreach(src ${test_srcs})
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${src})
  get_filename_component(dir ${rel} DIRECTORY)
  string(REPLACE "/" "_" dir_key "${dir}")
  string(REGEX REPLACE "\\.cc$" "" name ${rel})
  string(REPLACE "/" "_" name ${name})
  if(NOT DEFINED facefit_test_lib_${dir_key})
    message(FATAL_ERROR "tests/${dir}: no library mapped for this test folder in tests/CMakeLists.txt")
  endif()
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE ${FACEFIT_WARNINGS})
  target_link_libraries(${name} PRIVATE facefit_test_support ${facefit_test_lib_${dir_key}})
  if(dir_key STREQUAL "apps")
    add_dependencies(${name} facefit)  # Command-line tests run the built executable.
  endif()
  if(name STREQUAL "apps_viewer_browser_test")
    # Alone: they measure the page's time to interactive, which other tests' load would inflate.
    gtest_discover_tests(${name} TEST_PREFIX "${name}." DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE)
  else()
    gtest_discover_tests(${name} TEST_PREFIX "${name}." DISCOVERY_TIMEOUT 60)
  endif()
endforeach()
