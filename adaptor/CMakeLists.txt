# What a simulation links: the C API, decks, the frame pipeline, particle files (no GL here).
# The viewer page goes into the library, which writes it next to the frames.
osao_embed_files(${CMAKE_CURRENT_BINARY_DIR}/viewer_page.cpp viewer_file
  ${PROJECT_SOURCE_DIR}/viewer/viewer.html)
add_library(osao_adaptor OBJECT api.cpp deck.cpp image_stream.cpp movie.cpp output_dir.cpp
  parallel.cpp particle_file.cpp pipeline.cpp run.cpp settings.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/viewer_page.cpp)
target_include_directories(osao_adaptor PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(osao_adaptor PUBLIC osao_render MPI::MPI_C)
# The C API only: keep the deprecated MPI C++ bindings out of C++ translation units.
target_compile_definitions(osao_adaptor PUBLIC OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)

# libosao: the renderer and the adaptor. Only the C API (OSAO_API) and the classes marked
# OSAO_EXPORT are visible.
add_library(osao SHARED $<TARGET_OBJECTS:osao_render> $<TARGET_OBJECTS:osao_adaptor>)
add_library(osao::osao ALIAS osao)
generate_export_header(osao EXPORT_FILE_NAME ${PROJECT_BINARY_DIR}/include/osao_export.h)
# GL, GLM and the renderer's headers stay inside: a simulation sees osao.h (and osao.hpp).
target_link_libraries(osao
  PRIVATE glm::glm OpenGL::OpenGL OpenMP::OpenMP_CXX OpenGL::EGL MPI::MPI_C
    PkgConfig::LIBDEFLATE ${CMAKE_DL_LIBS})
target_include_directories(osao
  PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/render>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>)
set_target_properties(osao PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
install(TARGETS osao EXPORT osaoTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES include/osao/osao.h include/osao/osao.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/osao)

add_executable(osao-render osao_render.cpp)
target_link_libraries(osao-render PRIVATE osao_adaptor osao_render)
install(TARGETS osao-render RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# osao-imd: a running simulation's IMD stream into an osao stream, through the C API alone.
find_package(Threads REQUIRED)
add_library(osao_imd_client STATIC tools/imd_client.cpp tools/lammps_data.cpp)
target_include_directories(osao_imd_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tools)
add_executable(osao-imd tools/osao_imd.cpp)
target_link_libraries(osao-imd PRIVATE osao osao_imd_client Threads::Threads)
install(TARGETS osao-imd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fortran/CMakeLists.txt)
  add_subdirectory(fortran)
endif()
