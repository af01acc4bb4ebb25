# capture: frames, the frame pool, sources (replay, demo, Aravis, V4L2, libcamera), recordings. Qt-free.
# libflame_capture.so is the library; the camera backends that need large libraries and OpenCV's
# video and image codecs are modules of their own (libflame_capture_NAME.so, capture/Module.h),
# loaded when a URI or file needs them, so that a command touching neither does not load some 250
# shared libraries at start-up.
set(CAPTURE_SOURCES
    Acquisition.cpp
    AutoExposure.cpp
    AutoExposureConsumer.cpp
    BackendSupport.cpp
    CaptureSource.cpp
    ConvertSession.cpp
    DataDir.cpp
    Features.cpp
    FileIo.cpp
    Frame.cpp
    FramePool.cpp
    FrameSequence.cpp
    Module.cpp
    OutputPolicy.cpp
    PngFile.cpp
    QuietLibraries.cpp
    RecordingInfo.cpp
    RecordingReader.cpp
    RecordingSession.cpp
    RecordingWriter.cpp
    Roi.cpp
    SourceFactory.cpp
    TakeSession.cpp
    TiffFile.cpp
    TiffStack.cpp
    TriggerLedger.cpp
    replay/ReplaySource.cpp
    formats/PixelFormat.cpp
    formats/Unpackers.cpp
    v4l2/V4l2Controls.cpp
    v4l2/V4l2Device.cpp
    v4l2/V4l2Source.cpp
)
add_library(flame_capture SHARED ${CAPTURE_SOURCES})
flame_target_defaults(flame_capture)
target_link_libraries(flame_capture
  PUBLIC opencv_core nlohmann_json::nlohmann_json
  PRIVATE opencv_imgproc PkgConfig::TIFF PNG::PNG ZLIB::ZLIB Threads::Threads ${CMAKE_DL_LIBS})
# The bundled fixture recordings of this source tree (capture/DataDir.h; $FLAME_DATA_DIR overrides).
set_source_files_properties(DataDir.cpp PROPERTIES COMPILE_DEFINITIONS FLAME_DATA_DIR="${PROJECT_SOURCE_DIR}/fixtures/data")

# flame_capture_module(NAME SOURCES... LIBS ...): libflame_capture_NAME.so, linked to flame_capture
# and to its own libraries (PUBLIC: tests of its internals link it and include its headers).
function(flame_capture_module name)
  cmake_parse_arguments(M "" "" "SOURCES;LIBS" ${ARGN})
  add_library(flame_capture_${name} SHARED ${M_SOURCES})
  flame_target_defaults(flame_capture_${name})
  target_link_libraries(flame_capture_${name} PUBLIC flame_capture ${M_LIBS})
  # Built whenever the library is, so that a program never finds a module older than itself.
  add_dependencies(flame_capture_modules flame_capture_${name})
endfunction()
add_custom_target(flame_capture_modules ALL)

flame_capture_module(media SOURCES media/MediaModule.cpp LIBS opencv_videoio opencv_imgcodecs)
if(ARAVIS_FOUND)
  flame_capture_module(aravis
      SOURCES aravis/AravisFeatures.cpp
              aravis/AravisModule.cpp
              aravis/AravisSource.cpp
              aravis/ArrivedBytes.cpp
              aravis/DemoCamera.cpp
              aravis/FrameIdUnwrapper.cpp
              aravis/GvcpClient.cpp
      LIBS PkgConfig::ARAVIS opencv_imgproc Threads::Threads)
  target_compile_definitions(flame_capture PUBLIC FLAME_HAVE_ARAVIS=1)
endif()
if(LIBCAMERA_FOUND)
  flame_capture_module(libcamera
      SOURCES libcamera/LibcameraControls.cpp
              libcamera/LibcameraFormats.cpp
              libcamera/LibcameraModule.cpp
              libcamera/LibcameraSource.cpp
      LIBS PkgConfig::LIBCAMERA Threads::Threads)
  target_compile_definitions(flame_capture PUBLIC FLAME_HAVE_LIBCAMERA=1)
endif()
