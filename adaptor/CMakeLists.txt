# Input side: particle files and the keyword vocabulary (no GL here).
add_library(osao_input STATIC particle_file.cpp pipeline.cpp settings.cpp)
target_include_directories(osao_input PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(osao_input PUBLIC osao_render)

add_executable(osao-render osao_render.cpp)
target_link_libraries(osao-render PRIVATE osao_input)
install(TARGETS osao-render RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
