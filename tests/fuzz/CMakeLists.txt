# libFuzzer targets, one per parser (built with -DFACEFIT_FUZZ=ON and clang; see the top-level
# CMakeLists.txt for the sanitizer flags every library then gets). Run them with `make fuzz` or
# `make fuzz-smoke` (tests/fuzz/run_fuzzers.sh).
set(facefit_fuzzers ply obj frgc_abs frgc_abs_gz vrml bnd landmark_csv index_list image transform_json)

foreach(name ${facefit_fuzzers})
  add_executable(${name}_fuzzer ${name}_fuzzer.cc)
  target_include_directories(${name}_fuzzer PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_compile_options(${name}_fuzzer PRIVATE ${FACEFIT_WARNINGS})
  target_link_libraries(${name}_fuzzer PRIVATE facefit_io)
  target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer)
  list(APPEND facefit_fuzzer_targets ${name}_fuzzer)
endforeach()
# stb's decoders compiled with the instrumentation (facefit_io itself links the prebuilt libstb).
target_sources(image_fuzzer PRIVATE stb_image_instrumented.cc)
# Two findings inside Debian 12's stb that ReadImage cannot screen for and that touch no memory
# they should not, so these two checks are dropped, and only for stb (the inputs are kept in
# regressions/image/): memcpy(NULL, p, 0) for an empty first IDAT chunk (a null pointer with a
# real size still faults under ASan), and the JPEG bit reader shifting by more than 31 once
# corrupt entropy-coded data drives its bit count negative (garbage bits, bounded symbols).
set_source_files_properties(stb_image_instrumented.cc PROPERTIES
                            COMPILE_OPTIONS "-fno-sanitize=nonnull-attribute,shift-exponent")

# Writes the seed corpora: make_fuzz_seeds OUT_DIR.
add_executable(make_fuzz_seeds make_fuzz_seeds.cc)
target_compile_options(make_fuzz_seeds PRIVATE ${FACEFIT_WARNINGS})
target_link_libraries(make_fuzz_seeds PRIVATE facefit_io)

add_custom_target(fuzzers DEPENDS ${facefit_fuzzer_targets} make_fuzz_seeds)
