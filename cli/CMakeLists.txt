# flamectl: one binary, one file per subcommand (each registers itself in the command table).
set(CLI_SOURCES
    Output.cpp
    main.cpp
    commands/Convert.cpp
    commands/Curate.cpp
    commands/Dark.cpp
    commands/Demo.cpp
    commands/Devices.cpp
    commands/Features.cpp
    commands/Fit.cpp
    commands/Fixtures.cpp
    commands/Info.cpp
    commands/Learn.cpp
    commands/Record.cpp
    commands/Report.cpp
    commands/Synth.cpp
)
add_executable(flamectl ${CLI_SOURCES})
target_compile_options(flamectl PRIVATE ${FLAME_WARNINGS})
target_include_directories(flamectl PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(flamectl PRIVATE flame_core flame_calibration flame_capture flame_fixtures
                      CLI11::CLI11 nlohmann_json::nlohmann_json opencv_imgproc)
# The camera backends and video codecs it loads when a command needs them (capture/Module.h).
add_dependencies(flamectl flame_capture_modules)
