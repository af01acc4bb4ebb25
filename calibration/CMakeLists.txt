# calibration: master darks, noise and hot-pixel maps, the .fldark file. Qt-free.
set(CALIBRATION_SOURCES
    DarkBuilder.cpp
    DarkCorrector.cpp
    DarkFile.cpp
    DarkHeader.cpp
    MasterDark.cpp
    RobustStats.cpp
)
if(CALIBRATION_SOURCES)
  add_library(flame_calibration STATIC ${CALIBRATION_SOURCES})
else()
  add_library(flame_calibration INTERFACE)
endif()
if(CALIBRATION_SOURCES)
  flame_target_defaults(flame_calibration)
  target_link_libraries(flame_calibration PUBLIC flame_capture opencv_core
                        PRIVATE opencv_imgproc nlohmann_json::nlohmann_json PkgConfig::TIFF)
else()
  target_link_libraries(flame_calibration INTERFACE flame_capture)
endif()
