# capture: frames, the frame pool, sources (replay, demo, Aravis, V4L2, libcamera), recordings. Qt-free.
file(GLOB CAPTURE_SOURCES CONFIGURE_DEPENDS *.cpp replay/*.cpp formats/*.cpp v4l2/*.cpp)
add_library(flame_capture STATIC ${CAPTURE_SOURCES})
flame_target_defaults(flame_capture)
target_link_libraries(flame_capture
  PUBLIC opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_videoio nlohmann_json::nlohmann_json PkgConfig::TIFF
          ZLIB::ZLIB Threads::Threads)
target_link_libraries(flame_capture PUBLIC nlohmann_json::nlohmann_json)
# The bundled fixture recordings of this source tree (capture/DataDir.h; $FLAME_DATA_DIR overrides).
set_source_files_properties(DataDir.cpp PROPERTIES COMPILE_DEFINITIONS FLAME_DATA_DIR="${PROJECT_SOURCE_DIR}/fixtures/data")

if(ARAVIS_FOUND)
  file(GLOB CAPTURE_ARAVIS CONFIGURE_DEPENDS aravis/*.cpp)
  target_sources(flame_capture PRIVATE ${CAPTURE_ARAVIS})
  target_link_libraries(flame_capture PRIVATE PkgConfig::ARAVIS)
  target_compile_definitions(flame_capture PUBLIC FLAME_HAVE_ARAVIS=1)
endif()
if(LIBCAMERA_FOUND)
  file(GLOB CAPTURE_LIBCAMERA CONFIGURE_DEPENDS libcamera/*.cpp)
  target_sources(flame_capture PRIVATE ${CAPTURE_LIBCAMERA})
  target_link_libraries(flame_capture PRIVATE PkgConfig::LIBCAMERA)
  target_compile_definitions(flame_capture PUBLIC FLAME_HAVE_LIBCAMERA=1)
endif()
