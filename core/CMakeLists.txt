# core: curation, the flame model, dynamics learning, synthesis — one static library per folder. Qt-free.
# flame_core is the umbrella the front ends link.
function(flame_core_module name)
  cmake_parse_arguments(M "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  list(TRANSFORM M_SOURCES PREPEND ${name}/)
  set(srcs ${M_SOURCES})
  if(srcs)
    add_library(flame_core_${name} STATIC ${srcs})
    flame_target_defaults(flame_core_${name})
    target_link_libraries(flame_core_${name} PUBLIC ${M_PUBLIC_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  else()
    add_library(flame_core_${name} INTERFACE)
    target_link_libraries(flame_core_${name} INTERFACE ${M_PUBLIC_DEPS})
  endif()
endfunction()

flame_core_module(curation
                  SOURCES AnalysisConsumer.cpp AnalysisRegion.cpp BackgroundModel.cpp CurationOptions.cpp Curator.cpp
                          FrameAnalyzer.cpp RunSelector.cpp Selection.cpp Verdict.cpp
                  PUBLIC_DEPS flame_capture flame_calibration opencv_core
                  PRIVATE_DEPS opencv_imgproc nlohmann_json::nlohmann_json)
flame_core_module(learning
                  SOURCES ArProcess.cpp AugmentedKalman.cpp EmCondensationLearner.cpp EmDriver.cpp
                          EmKalmanLearner.cpp Learner.cpp LeastSquaresLearner.cpp Regularisation.cpp
                          SufficientStats.cpp TimeSeries.cpp
                  PUBLIC_DEPS flame_capture Eigen3::Eigen
                  PRIVATE_DEPS nlohmann_json::nlohmann_json)
flame_core_module(model
                  SOURCES ColourTransfer.cpp CubicSpline.cpp FitSession.cpp FlameModel.cpp FrameConditioner.cpp
                          FrameStream.cpp HeldOut.cpp LearnSession.cpp ModelFile.cpp ModelInput.cpp ModelOptions.cpp Quality.cpp
                          Reconstructor.cpp ReportSession.cpp SequenceFrameStream.cpp ShapeEstimator.cpp
                          ShapeRefiner.cpp ShapeWarp.cpp
                  PUBLIC_DEPS flame_capture flame_calibration flame_core_curation flame_core_learning opencv_core Eigen3::Eigen
                  PRIVATE_DEPS opencv_imgproc nlohmann_json::nlohmann_json Threads::Threads)
flame_core_module(synthesis
                  SOURCES Colormap.cpp DisplayMapping.cpp FlameBlend.cpp FrameOutput.cpp Manipulation.cpp RealismReport.cpp
                          Plots.cpp SideBySideCanvas.cpp Spectrum.cpp SynthesisSession.cpp Synthesizer.cpp VideoEncoder.cpp
                  PUBLIC_DEPS flame_core_model flame_core_learning opencv_core
                  PRIVATE_DEPS opencv_imgproc nlohmann_json::nlohmann_json Threads::Threads)

add_library(flame_core INTERFACE)
target_link_libraries(flame_core INTERFACE flame_core_curation flame_core_learning flame_core_model flame_core_synthesis)
