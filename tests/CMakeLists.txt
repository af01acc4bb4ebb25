# Tests mirror the modules: every folder below tests/ with *_test.cpp files becomes one GoogleTest
# executable (tests/core/model → core_model_tests); each test case is a ctest test.
# Labels: the top folder (capture, calibration, core, cli, fixtures, gui, integration, layout) and
# "unit", except integration/ and gui/ which carry their own label instead.
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(flame_testsupport INTERFACE)
target_compile_definitions(flame_testsupport INTERFACE
  FLAME_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FLAME_BINARY_DIR="${PROJECT_BINARY_DIR}"
  FLAMECTL_PATH="$<TARGET_FILE:flamectl>")
target_include_directories(flame_testsupport INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

set(FLAME_TEST_ENV
  "ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:detect_odr_violation=0"
  "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0"
  "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1"
  "QT_QPA_PLATFORM=offscreen"
  "FLAME_TEST_TMP=${PROJECT_BINARY_DIR}/test-tmp")

set(FLAME_TEST_SUPPORT_SOURCES
    support/Synthetic.cpp
    support/TestSupport.cpp
)

# flame_test_folder(REL FILE...): one test binary per folder, REL_tests (tests/core/model →
# core_model_tests), built from the files named (within the folder) and the support sources.
function(flame_test_folder rel)
  string(REPLACE "/" "_" name ${rel})
  string(REGEX MATCH "^[^/]+" top ${rel})
  if(top STREQUAL "gui" AND NOT TARGET flamestudio)
    return()
  endif()
  set(srcs ${ARGN})
  list(TRANSFORM srcs PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/${rel}/)
  add_executable(${name}_tests ${srcs} ${FLAME_TEST_SUPPORT_SOURCES})
  target_compile_options(${name}_tests PRIVATE ${FLAME_WARNINGS})
  # A folder's tests link the library of the same name when there is one (tests/core/model →
  # flame_core_model), so that a module's tests build without the rest; otherwise everything.
  # tests/capture/v4l2 has no flame_capture_v4l2: it links flame_capture, the nearest enclosing one.
  set(probe ${name})
  set(under_test flame_core flame_calibration flame_capture flame_fixtures)
  if(TARGET flame_capture_aravis)  # the demo camera's classes, used directly by the integration and studio tests
    list(APPEND under_test flame_capture_aravis)
  endif()
  while(probe)
    if(TARGET flame_${probe})
      set(under_test flame_${probe})
      break()
    endif()
    string(FIND ${probe} "_" cut REVERSE)
    if(cut LESS 0)
      break()
    endif()
    string(SUBSTRING ${probe} 0 ${cut} probe)
  endwhile()
  target_link_libraries(${name}_tests PRIVATE flame_testsupport ${under_test} GTest::gtest GTest::gmock
                        GTest::gtest_main nlohmann_json::nlohmann_json opencv_imgproc opencv_imgcodecs opencv_videoio
                        Threads::Threads)
  # The sources under test load capture's modules at run time (capture/Module.h).
  add_dependencies(${name}_tests flame_capture_modules)
  if(top STREQUAL "gui")
    find_package(Qt6 REQUIRED COMPONENTS Test)
    target_link_libraries(${name}_tests PRIVATE flame_gui Qt6::Test)
    if(TARGET flame_capture_aravis)  # the camera page's tests open the demo camera's classes directly
      target_link_libraries(${name}_tests PRIVATE flame_capture_aravis)
    endif()
    # The studio lists the cameras when its window opens, which loads the libcamera module and, with
    # it, LTTng's threads. Loaded by dlopen, their thread-local storage is dynamic, where
    # LeakSanitizer's stop-the-world tracer has been seen to fault at exit after a passing test
    # ("Tracer caught signal 11", google/sanitizers#1353). Linked here, it loads at start-up instead.
    if(TARGET flame_capture_libcamera)
      target_link_libraries(${name}_tests PRIVATE flame_capture_libcamera)
    endif()
  endif()
  if(top STREQUAL "integration" OR top STREQUAL "gui")
    set(labels ${top})
  else()
    set(labels "${top};unit")
  endif()
  if(top STREQUAL "cli" OR top STREQUAL "integration")
    add_dependencies(${name}_tests flamectl)
  endif()
  # The studio's tests measure event-loop stalls against 100 ms: they run alone, so that another
  # test sharing the two cores cannot be what holds the GUI thread off.
  set(serial FALSE)
  if(top STREQUAL "gui")
    set(serial TRUE)
  endif()
  # The Aravis tests each start a GigE camera on 127.0.0.1:3956, one at a time (they also take a
  # file lock, support/GigeFakes.h, for runs outside ctest). Told so, ctest runs another test in the
  # second slot instead of one that would wait on the lock; they mostly wait on 40 fps streams.
  set(locks "")
  if(rel STREQUAL "integration/aravis")
    set(locks RESOURCE_LOCK gige_loopback)
  endif()
  gtest_discover_tests(${name}_tests
    TEST_PREFIX "${rel}/"
    DISCOVERY_MODE PRE_TEST
    DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS "${labels}" ENVIRONMENT "${FLAME_TEST_ENV}" TIMEOUT 600 RUN_SERIAL ${serial} ${locks})
endfunction()

flame_test_folder(calibration dark_builder_test.cpp dark_corrector_test.cpp dark_file_test.cpp)
flame_test_folder(capture
    acquisition_test.cpp
    auto_exposure_test.cpp
    backend_support_test.cpp
    data_dir_test.cpp
    features_test.cpp
    file_io_test.cpp
    frame_pool_test.cpp
    output_policy_test.cpp
    png_file_test.cpp
    recording_mutation_test.cpp
    recording_test.cpp
    replay_test.cpp
    roi_test.cpp
    trigger_test.cpp
)
target_link_libraries(capture_tests PRIVATE PkgConfig::TIFF)  # replay_test writes TIFFs of every layout with libtiff
flame_test_folder(capture/aravis ArrivedBytes_test.cpp FrameIdUnwrapper_test.cpp GvcpClient_test.cpp)
flame_test_folder(capture/formats PixelFormat_test.cpp)
flame_test_folder(capture/libcamera LibcameraControls_test.cpp LibcameraFormats_test.cpp LibcameraRealCamera_test.cpp)
if(LIBCAMERA_FOUND)
  target_link_libraries(capture_libcamera_tests PRIVATE PkgConfig::LIBCAMERA)  # they build real ControlInfoMaps
endif()
flame_test_folder(capture/v4l2 FakeV4l2Device.cpp V4l2RealDevice_test.cpp V4l2Source_test.cpp)
flame_test_folder(cli
    auto_exposure_cli_test.cpp
    colour_cli_test.cpp
    curate_cli_test.cpp
    damaged_corpus_test.cpp
    dark_cli_test.cpp
    fixtures_cli_test.cpp
    learn_cli_test.cpp
    model_cli_test.cpp
    modules_cli_test.cpp
    output_policy_cli_test.cpp
    record_cli_test.cpp
    synth_cli_test.cpp
    takes_cli_test.cpp
)
flame_test_folder(core/curation
    analysis_consumer_test.cpp
    analysis_region_test.cpp
    background_model_test.cpp
    curator_test.cpp
    frame_analyzer_test.cpp
    run_selector_test.cpp
    selection_test.cpp
)
flame_test_folder(core/learning
    ArProcess_test.cpp
    Learner_test.cpp
    Regularisation_test.cpp
    TimeSeries_test.cpp
)
flame_test_folder(core/model
    colour_transfer_test.cpp
    flame_model_test.cpp
    learn_session_test.cpp
    model_file_test.cpp
    refine_held_out_test.cpp
    sessions_test.cpp
    shape_test.cpp
)
flame_test_folder(core/synthesis synthesis_test.cpp)
flame_test_folder(fixtures fixture_generator_test.cpp fixture_parts_test.cpp)
flame_test_folder(gui
    StudioTestSupport.cpp
    auto_exposure_page_test.cpp
    camera_page_test.cpp
    curation_mask_test.cpp
    feature_browser_test.cpp
    frame_view_test.cpp
    realism_view_test.cpp
    screenshot_test.cpp
    workflow_test.cpp
)
flame_test_folder(integration/aravis AravisLoopback_test.cpp AutoExposureDemo_test.cpp Binning_test.cpp Takes_test.cpp
    Triggers_test.cpp)
flame_test_folder(integration/calibration dark_fixture_test.cpp)
flame_test_folder(integration/curation curation_accuracy_test.cpp real_footage_test.cpp)
flame_test_folder(integration/learning learning_accuracy_test.cpp)
flame_test_folder(integration/recording disk_full_test.cpp kill_recording_test.cpp kill_writes_test.cpp)

# The screenshot test, run under Xvfb (a real X server, not the offscreen platform) into the build
# folder; docs/screenshots is refreshed by running it with FLAME_SCREENSHOTS=docs/screenshots.
find_program(FLAME_XVFB_RUN xvfb-run)
if(TARGET flamestudio AND FLAME_XVFB_RUN)
  set(FLAME_XVFB_ENV ${FLAME_TEST_ENV})
  list(FILTER FLAME_XVFB_ENV EXCLUDE REGEX "^QT_QPA_PLATFORM=")
  add_test(NAME gui/Screenshots.UnderXvfb
           COMMAND ${FLAME_XVFB_RUN} -a $<TARGET_FILE:gui_tests> --gtest_filter=Screenshots.EveryPage)
  set_tests_properties(gui/Screenshots.UnderXvfb PROPERTIES LABELS gui RUN_SERIAL TRUE TIMEOUT 600
                       ENVIRONMENT "${FLAME_XVFB_ENV};FLAME_SCREENSHOTS=${PROJECT_BINARY_DIR}/screenshots")
endif()

# Source-tree rules that a test checks (Qt stays in gui/, every file opens with a description).
add_test(NAME layout/qt_only_in_gui COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/layout/check_layout.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(layout/qt_only_in_gui PROPERTIES LABELS "layout;unit")

# scripts/check-deps on this build: every Debian package the build uses is in scripts/deps.txt or a
# hard dependency of one there (and a package removed from the list is named).
add_test(NAME layout/deps_listed COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/layout/check_deps_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(layout/deps_listed PROPERTIES LABELS "layout;unit" TIMEOUT 300)

# scripts/check-skips (run by scripts/test after ctest): a skip not in tests/allowed-skips.txt fails.
add_test(NAME layout/skips_allowed COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/layout/check_skips_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(layout/skips_allowed PROPERTIES LABELS "layout;unit")
add_test(NAME layout/format_checked COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/layout/check_format_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(layout/format_checked PROPERTIES LABELS "layout;unit")
