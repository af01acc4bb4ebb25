# Benchmarks: each bench/*_bench.cpp listed here is one executable that measures, checks its output and prints its figures.
find_package(benchmark REQUIRED)
set(BENCH_FILES
    aravis_pipeline_bench.cpp
    aravis_soak_bench.cpp
    commands_bench.cpp
    auto_exposure_bench.cpp
    curation_bench.cpp
    dark_apply_bench.cpp
    demo_bench.cpp
    export_bench.cpp
    fixtures_bench.cpp
    ingest_bench.cpp
    learning_bench.cpp
    live_rate_bench.cpp
    model_bench.cpp
    recording_bench.cpp
    startup_bench.cpp
    synthesis_bench.cpp
    unpack_bench.cpp
)
foreach(f ${BENCH_FILES})
  get_filename_component(name ${f} NAME_WE)
  add_executable(${name} ${f})
  target_compile_options(${name} PRIVATE ${FLAME_WARNINGS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE FLAME_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(${name} PRIVATE flame_core flame_calibration flame_capture flame_fixtures
                        benchmark::benchmark nlohmann_json::nlohmann_json opencv_imgproc opencv_imgcodecs Threads::Threads)
  if(TARGET flame_capture_aravis)  # the Aravis benches drive the demo camera's classes directly
    target_link_libraries(${name} PRIVATE flame_capture_aravis)
  endif()
  add_dependencies(${name} flame_capture_modules)
endforeach()
# The demo bench times the flamectl a user runs, as a whole process.
target_compile_definitions(demo_bench PRIVATE FLAMECTL_PATH="$<TARGET_FILE:flamectl>")
add_dependencies(demo_bench flamectl)
# So do the start-up, whole-command, ingest, export and live-rate benches.
foreach(b startup_bench commands_bench ingest_bench export_bench live_rate_bench)
  target_compile_definitions(${b} PRIVATE FLAMECTL_PATH="$<TARGET_FILE:flamectl>")
  add_dependencies(${b} flamectl)
endforeach()
