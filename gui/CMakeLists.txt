# gui: flamestudio, the Qt6 front end over the same libraries flamectl uses.
set(GUI_SOURCES
    BackgroundJob.cpp
    CameraPage.cpp
    CurationPage.cpp
    DarkPage.cpp
    DisplayMapper.cpp
    FeatureBrowser.cpp
    FitPage.cpp
    FrameView.cpp
    HistogramView.cpp
    MainWindow.cpp
    PreviewPage.cpp
    PreviewWorker.cpp
    RealismView.cpp
    SourceController.cpp
    StudioSession.cpp
    TimelineView.cpp
)
if(GUI_SOURCES)
  find_package(Qt6 REQUIRED COMPONENTS Widgets Charts Test)
  set(CMAKE_AUTOMOC ON)
  add_library(flame_gui STATIC ${GUI_SOURCES})
  target_compile_options(flame_gui PRIVATE ${FLAME_WARNINGS})
  # moc needs no generated header of the libraries: let it run before they are built.
  set_target_properties(flame_gui PROPERTIES AUTOGEN_ORIGIN_DEPENDS OFF)
  target_include_directories(flame_gui PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(flame_gui PUBLIC flame_core flame_calibration flame_capture Qt6::Widgets Qt6::Charts
                        PRIVATE nlohmann_json::nlohmann_json)
  add_executable(flamestudio app/main.cpp)
  target_compile_options(flamestudio PRIVATE ${FLAME_WARNINGS})
  target_link_libraries(flamestudio PRIVATE flame_gui)
  add_dependencies(flamestudio flame_capture_modules)  # loaded when a URI or file needs them
else()
  add_custom_target(flame_gui)
endif()
