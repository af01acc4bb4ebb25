# libFuzzer targets for every file Flame Studio reads (built with clang, -DFLAME_BUILD_FUZZ=ON).
# Each tests/fuzz/fuzz_NAME.cpp becomes fuzz_NAME; ctest runs each for FLAME_FUZZ_SECONDS on its
# seed corpus in tests/fuzz/corpus/NAME/ (copied, so runs never write into the source tree).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "FLAME_BUILD_FUZZ needs clang (CXX=clang++)")
endif()
set(FLAME_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz target runs under ctest")
enable_testing()
# Two ways to build them:
# - the "Fuzz" build type (bench/fuzz): every library file is instrumented for coverage, a build of
#   its own, for long runs;
# - any other (clang) build, e.g. scripts/test's Asan one: the fuzz targets link that build's own
#   libraries, and only the files that parse what a user hands in are instrumented (coverage
#   feedback where the fuzzer needs it). The numerical code the other tests exercise stays
#   uninstrumented and as fast as it was, and no second build of every library is needed: on a
#   fresh machine that second build was a third of scripts/test's time. ArProcess.cpp (the ARP.json
#   reader, but mostly the process's numerics) is left out for the same reason; its reader still
#   runs under ASan + UBSan on every input.
if(NOT CMAKE_BUILD_TYPE STREQUAL "Fuzz")
  set(flame_fuzz_parsers
      flame_capture capture/FileIo.cpp
      flame_capture capture/RecordingInfo.cpp
      flame_capture capture/RecordingReader.cpp
      flame_capture capture/Roi.cpp
      flame_capture capture/TiffFile.cpp
      flame_calibration calibration/DarkFile.cpp
      flame_core_model core/model/ModelFile.cpp
      flame_core_curation core/curation/Selection.cpp
      flame_core_learning core/learning/TimeSeries.cpp
      flame_core_synthesis core/synthesis/Colormap.cpp
      flame_core_synthesis core/synthesis/FlameBlend.cpp
      flame_core_synthesis core/synthesis/Manipulation.cpp)
  while(flame_fuzz_parsers)
    list(POP_FRONT flame_fuzz_parsers target file)
    if(NOT EXISTS ${PROJECT_SOURCE_DIR}/${file})
      message(FATAL_ERROR "tests/fuzz: ${file} is listed as a parser to instrument but does not exist")
    endif()
    set_property(SOURCE ${PROJECT_SOURCE_DIR}/${file} TARGET_DIRECTORY ${target} APPEND PROPERTY COMPILE_OPTIONS
                 -fsanitize=fuzzer-no-link)
  endwhile()
endif()
add_custom_target(flame_fuzz_all)
set(FUZZ_FILES
    fuzz_calibration.cpp
    fuzz_lut.cpp
    fuzz_model.cpp
    fuzz_options.cpp
    fuzz_recording.cpp
    fuzz_selection.cpp
    fuzz_series.cpp
)
foreach(f ${FUZZ_FILES})
  get_filename_component(name ${f} NAME_WE)
  string(REPLACE "fuzz_" "" short ${name})
  add_executable(${name} ${f})
  add_dependencies(flame_fuzz_all ${name})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests)
  # The recording reader's target needs only capture, so scripts/test can build it quickly.
  if(short STREQUAL "recording")
    target_link_libraries(${name} PRIVATE flame_capture nlohmann_json::nlohmann_json)
  else()
    target_link_libraries(${name} PRIVATE flame_core flame_calibration flame_capture nlohmann_json::nlohmann_json)
  endif()
  set(work ${CMAKE_CURRENT_BINARY_DIR}/work/${short})
  add_test(NAME fuzz/${short}
           COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=0
                   ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh $<TARGET_FILE:${name}> ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${short} ${work} ${FLAME_FUZZ_SECONDS})
  set_tests_properties(fuzz/${short} PROPERTIES LABELS "fuzz" TIMEOUT 600)
endforeach()
