# libslcore: the Qt-free compute core. Built as a shared library so that codecs and other
# self-registering units are always linked in (a static archive would drop them).
file(GLOB_RECURSE SLCORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(slcore SHARED ${SLCORE_SOURCES})
target_include_directories(slcore PUBLIC ${CMAKE_SOURCE_DIR}/src ${PCL_INCLUDE_DIRS})
target_compile_definitions(slcore PUBLIC ${PCL_DEFINITIONS}
  SLSTUDIO_RESOURCE_DIR="${SLSTUDIO_RESOURCE_DIR}")
target_link_libraries(slcore PUBLIC ${OpenCV_LIBS} Eigen3::Eigen ${PCL_COMMON_LIBRARIES}
  ${PCL_IO_LIBRARIES} Threads::Threads)
