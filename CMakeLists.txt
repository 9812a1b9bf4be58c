cmake_minimum_required(VERSION 3.18)
project(facefit VERSION 0.1 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FACEFIT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(FACEFIT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # Under ASan, Eigen switches to its own aligned allocator (Eigen/src/Core/util/Memory.h), whose
  # blocks the prebuilt libceres (plain malloc) cannot free, and vice versa: heap-buffer-overflow
  # reports in every GradientChecker test. glibc's malloc already gives Eigen's 16-byte alignment.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

# libFuzzer targets of tests/fuzz (clang only). Every library gets ASan+UBSan and the fuzzer's
# coverage instrumentation; only the *_fuzzer executables link libFuzzer's main.
option(FACEFIT_FUZZ "Build the libFuzzer targets of tests/fuzz (needs clang)" OFF)
if(FACEFIT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "FACEFIT_FUZZ=ON needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=address,undefined -fsanitize=fuzzer-no-link
                      -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(gflags REQUIRED)
find_package(glog REQUIRED)
find_package(nanoflann REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
find_package(TinyGLTF REQUIRED)

# stb ships a pkg-config file only; CHOLMOD (SuiteSparse 5) ships no CMake config.
find_path(STB_INCLUDE_DIR stb_image.h PATH_SUFFIXES stb REQUIRED)
find_library(STB_LIBRARY stb REQUIRED)
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
# The OpenMP runtime CHOLMOD links (GCC's libgomp, whichever compiler builds facefit), to size
# CHOLMOD's thread teams (util/parallel.h). facefit's own code is not compiled with OpenMP, so
# Eigen starts no OpenMP teams of its own.
find_library(GOMP_LIBRARY NAMES gomp libgomp.so.1 REQUIRED)

include_directories(SYSTEM ${STB_INCLUDE_DIR} ${CHOLMOD_INCLUDE_DIR})
set(FACEFIT_WARNINGS -Wall -Wextra)

# One static library per module; sources are globbed so a new file needs no CMake edit.
function(facefit_module name dir)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cc)
  list(FILTER srcs EXCLUDE REGEX "_test\\.cc$")
  if(srcs)
    add_library(${name} STATIC ${srcs})
    target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_options(${name} PRIVATE ${FACEFIT_WARNINGS})
    target_link_libraries(${name} PUBLIC ${ARGN})
  else()
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(${name} INTERFACE ${ARGN})
  endif()
endfunction()

facefit_module(facefit_util src/facefit/util Eigen3::Eigen glog::glog nlohmann_json::nlohmann_json Threads::Threads
               ${GOMP_LIBRARY})
facefit_module(facefit_mesh src/facefit/mesh facefit_util)
facefit_module(facefit_geometry src/facefit/geometry facefit_mesh nanoflann::nanoflann)
facefit_module(facefit_io src/facefit/io facefit_mesh tinyobjloader::tinyobjloader_double TinyGLTF::TinyGLTF ZLIB::ZLIB ${STB_LIBRARY})
facefit_module(facefit_correspond src/facefit/correspond facefit_geometry)
facefit_module(facefit_synth src/facefit/synth facefit_geometry facefit_io)
facefit_module(facefit_render src/facefit/render facefit_correspond facefit_io)
# The report's 3D viewer (src/viewer): three.js bundled by esbuild into one script, compiled into
# facefit_render. Without Node or src/viewer/node_modules (npm unreachable when the dependencies
# were installed) facefit builds without it, and reports say why they have no 3D view.
set(FACEFIT_VIEWER_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src/viewer)
set(FACEFIT_VIEWER_CC ${CMAKE_CURRENT_BINARY_DIR}/viewer/viewer_script.cc)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/viewer)
find_program(FACEFIT_NODE node)
if(FACEFIT_NODE AND EXISTS ${FACEFIT_VIEWER_DIR}/node_modules/esbuild/package.json
   AND EXISTS ${FACEFIT_VIEWER_DIR}/node_modules/three/package.json)
  add_custom_command(OUTPUT ${FACEFIT_VIEWER_CC}
    COMMAND ${FACEFIT_NODE} ${FACEFIT_VIEWER_DIR}/build.mjs ${FACEFIT_VIEWER_CC}
    DEPENDS ${FACEFIT_VIEWER_DIR}/viewer.js ${FACEFIT_VIEWER_DIR}/build.mjs
            ${FACEFIT_VIEWER_DIR}/package-lock.json
    COMMENT "Bundling the 3D viewer (three.js with esbuild)" VERBATIM)
else()
  if(NOT FACEFIT_NODE)
    set(FACEFIT_VIEWER_WHY "no node on this machine")
  else()
    set(FACEFIT_VIEWER_WHY "src/viewer/node_modules is missing (npm ci failed or never ran)")
  endif()
  message(STATUS "facefit: building without the 3D viewer: ${FACEFIT_VIEWER_WHY}")
  file(CONFIGURE OUTPUT ${FACEFIT_VIEWER_CC} CONTENT [[
// Generated by CMakeLists.txt: this build has no 3D viewer.
namespace facefit {
extern const char kViewerScript[];
const char kViewerScript[] = "";
extern const char kViewerBuildNote[];
const char kViewerBuildNote[] = "the viewer was not built: ${FACEFIT_VIEWER_WHY}; run scripts/install_deps.sh and rebuild";
}  // namespace facefit
]])
endif()
target_sources(facefit_render PRIVATE ${FACEFIT_VIEWER_CC})
facefit_module(facefit_solvers_closed_form solvers/closed_form facefit_geometry ${CHOLMOD_LIBRARY})
facefit_module(facefit_solvers_ceres solvers/ceres facefit_geometry Ceres::ceres)
facefit_module(facefit_pipeline src/facefit/pipeline facefit_correspond facefit_solvers_closed_form
               facefit_solvers_ceres facefit_synth facefit_render)

file(GLOB app_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/*.cc)
add_executable(facefit ${app_srcs})
target_compile_options(facefit PRIVATE ${FACEFIT_WARNINGS})
target_link_libraries(facefit PRIVATE facefit_pipeline gflags)

enable_testing()
add_subdirectory(tests)
if(FACEFIT_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
