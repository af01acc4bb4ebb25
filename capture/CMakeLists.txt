# capture: frames, the frame pool, sources (replay, demo, Aravis, V4L2, libcamera), recordings. Qt-free.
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
add_library(flame_capture STATIC ${CAPTURE_SOURCES})
flame_target_defaults(flame_capture)
target_link_libraries(flame_capture
  PUBLIC opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_videoio nlohmann_json::nlohmann_json PkgConfig::TIFF
          PNG::PNG ZLIB::ZLIB Threads::Threads)
target_link_libraries(flame_capture PUBLIC nlohmann_json::nlohmann_json)
# The bundled fixture recordings of this source tree (capture/DataDir.h; $FLAME_DATA_DIR overrides).
set_source_files_properties(DataDir.cpp PROPERTIES COMPILE_DEFINITIONS FLAME_DATA_DIR="${PROJECT_SOURCE_DIR}/fixtures/data")

if(ARAVIS_FOUND)
  set(CAPTURE_ARAVIS
      aravis/AravisFeatures.cpp
      aravis/AravisSource.cpp
      aravis/ArrivedBytes.cpp
      aravis/DemoCamera.cpp
      aravis/FrameIdUnwrapper.cpp
      aravis/GvcpClient.cpp
  )
  target_sources(flame_capture PRIVATE ${CAPTURE_ARAVIS})
  target_link_libraries(flame_capture PRIVATE PkgConfig::ARAVIS)
  target_compile_definitions(flame_capture PUBLIC FLAME_HAVE_ARAVIS=1)
endif()
if(LIBCAMERA_FOUND)
  set(CAPTURE_LIBCAMERA
      libcamera/LibcameraFormats.cpp
      libcamera/LibcameraSource.cpp
  )
  target_sources(flame_capture PRIVATE ${CAPTURE_LIBCAMERA})
  target_link_libraries(flame_capture PRIVATE PkgConfig::LIBCAMERA)
  target_compile_definitions(flame_capture PUBLIC FLAME_HAVE_LIBCAMERA=1)
endif()
