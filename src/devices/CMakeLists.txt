# libsldevices: camera and projector interfaces, registries and backends (no Qt).
# Optional backends live in backends/<name>_*.cpp and are added when their SDK is found.
file(GLOB SLDEVICES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(sldevices SHARED ${SLDEVICES_SOURCES})
target_link_libraries(sldevices PUBLIC slcore)
