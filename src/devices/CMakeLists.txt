# libsldevices: camera and projector interfaces, registries and backends (no Qt).
# Optional backends live in backends/<kind>_<name>.cpp and are added when their SDK is found.
file(GLOB SLDEVICES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(sldevices SHARED ${SLDEVICES_SOURCES})
target_link_libraries(sldevices PUBLIC slcore)

find_package(PkgConfig QUIET)
if(SLSTUDIO_WITH_ARAVIS AND PkgConfig_FOUND)
  pkg_check_modules(ARAVIS IMPORTED_TARGET aravis-0.8)
  if(ARAVIS_FOUND)
    target_sources(sldevices PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/backends/camera_aravis.cpp)
    target_link_libraries(sldevices PRIVATE PkgConfig::ARAVIS)
    target_compile_definitions(sldevices PUBLIC SLSTUDIO_HAVE_ARAVIS=1)
    message(STATUS "Aravis camera backend: enabled")
  else()
    message(STATUS "Aravis camera backend: disabled (aravis-0.8 not found)")
  endif()
endif()
