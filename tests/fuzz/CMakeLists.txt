# libFuzzer targets for every file Flame Studio reads (built with clang, -DFLAME_BUILD_FUZZ=ON).
# Each tests/fuzz/fuzz_NAME.cpp becomes fuzz_NAME; ctest runs each for FLAME_FUZZ_SECONDS on its
# seed corpus in tests/fuzz/corpus/NAME/ (copied, so runs never write into the source tree).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "FLAME_BUILD_FUZZ needs clang (CXX=clang++)")
endif()
set(FLAME_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz target runs under ctest")
enable_testing()
add_custom_target(flame_fuzz_all)
file(GLOB FUZZ_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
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
