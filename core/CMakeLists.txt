# core: curation, the flame model, dynamics learning, synthesis — one static library per folder. Qt-free.
# flame_core is the umbrella the front ends link.
function(flame_core_module name)
  cmake_parse_arguments(M "" "" "PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  if(srcs)
    add_library(flame_core_${name} STATIC ${srcs})
    flame_target_defaults(flame_core_${name})
    target_link_libraries(flame_core_${name} PUBLIC ${M_PUBLIC_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  else()
    add_library(flame_core_${name} INTERFACE)
    target_link_libraries(flame_core_${name} INTERFACE ${M_PUBLIC_DEPS})
  endif()
endfunction()

flame_core_module(curation PUBLIC_DEPS flame_capture flame_calibration opencv_core
                  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
flame_core_module(learning PUBLIC_DEPS flame_capture Eigen3::Eigen
                  PRIVATE_DEPS nlohmann_json::nlohmann_json)
flame_core_module(model PUBLIC_DEPS flame_capture flame_calibration flame_core_curation flame_core_learning opencv_core Eigen3::Eigen
                  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json Threads::Threads)
flame_core_module(synthesis PUBLIC_DEPS flame_core_model flame_core_learning opencv_core
                  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs opencv_videoio nlohmann_json::nlohmann_json Threads::Threads)

add_library(flame_core INTERFACE)
target_link_libraries(flame_core INTERFACE flame_core_curation flame_core_learning flame_core_model flame_core_synthesis)
