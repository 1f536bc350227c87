# slstudio-cli: one file per command, each registering itself (see command.h).
file(GLOB SLCLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(slstudio-cli ${SLCLI_SOURCES})
target_link_libraries(slstudio-cli PRIVATE slcore sldevices)
