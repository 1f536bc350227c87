# The SLStudio desktop application: the shared library `slapp` holds everything in this folder
# except main.cpp (globbed, so files added here join it automatically; shared, so compiled-in
# resources are always kept) and the `SLStudio` executable is main.cpp. Qt Test executables
# link slapp. Qt and VTK are found here only: nothing below src/app sees them.
find_package(Qt5 5.12 REQUIRED COMPONENTS Core Gui Widgets OpenGL Svg)
find_package(VTK 9 REQUIRED COMPONENTS
  CommonCore CommonDataModel CommonTransforms
  RenderingCore RenderingOpenGL2 RenderingAnnotation RenderingFreeType
  InteractionStyle GUISupportQt)

set(CMAKE_AUTOMOC ON)
set(CMAKE_AUTOUIC ON)
set(CMAKE_AUTORCC ON)
# Designer forms live in forms/ and are found through this search path.
set(CMAKE_AUTOUIC_SEARCH_PATHS ${CMAKE_SOURCE_DIR}/forms)

file(GLOB SLAPP_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
list(REMOVE_ITEM SLAPP_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
file(GLOB SLAPP_QRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/resources/*.qrc)

add_library(slapp SHARED ${SLAPP_SOURCES} ${SLAPP_QRC})
target_include_directories(slapp PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(slapp PUBLIC slcore sldevices Qt5::Core Qt5::Gui Qt5::Widgets Qt5::OpenGL
  Qt5::Svg PRIVATE ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS slapp MODULES ${VTK_LIBRARIES})

add_executable(SLStudio main.cpp)
target_link_libraries(SLStudio PRIVATE slapp)
target_compile_definitions(SLStudio PRIVATE SLSTUDIO_VERSION="${PROJECT_VERSION}")
