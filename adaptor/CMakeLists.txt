# What a simulation links: the C API over the adaptor's layers, each a folder (docs/design.md,
# "Layers"): stream/ (image files, output directory, movie, the writer) over render/, config/
# (the deck and its keywords) over stream/, frame/ (pipeline, ranks, MPI) over config/, and the
# run and the C API (run.cpp, api.cpp) on top. No GL here; tools/ is not in the library.
# The viewer page goes into the library, which writes it next to the frames.
osao_embed_files(${CMAKE_CURRENT_BINARY_DIR}/viewer_page.cpp viewer_file
  ${PROJECT_SOURCE_DIR}/viewer/viewer.html)
add_library(osao_adaptor OBJECT
  api.cpp
  run.cpp
  run_setup.cpp
  config/deck.cpp
  config/keywords_annotations.cpp
  config/keywords_ao.cpp
  config/keywords_dump_image.cpp
  config/keywords_output.cpp
  config/keywords_run.cpp
  config/keywords_style.cpp
  config/keywords_view.cpp
  config/label_text.cpp
  config/memory_budget.cpp
  config/settings.cpp
  frame/parallel.cpp
  frame/annotations.cpp
  frame/pipeline.cpp
  frame/ranks.cpp
  frame/renderers.cpp
  stream/frame_writer.cpp
  stream/image_io.cpp
  stream/image_stream.cpp
  stream/movie.cpp
  stream/output_dir.cpp
  stream/png_encode.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/viewer_page.cpp)
target_include_directories(osao_adaptor PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(osao_adaptor PUBLIC osao_render MPI::MPI_C PkgConfig::LIBDEFLATE
  ${CMAKE_DL_LIBS})
target_compile_definitions(osao_adaptor PRIVATE osao_EXPORTS)
# The C API only: keep the deprecated MPI C++ bindings out of C++ translation units.
target_compile_definitions(osao_adaptor PUBLIC OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)

# The formats other than PNG, through OpenImageIO, in a module image_io.cpp loads when a stream
# first needs one (image_oiio.cpp says why). Installed in LIBDIR/osao, beside libosao.
add_library(osao_oiio MODULE stream/image_oiio.cpp)
target_include_directories(osao_oiio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/stream
  ${PROJECT_SOURCE_DIR}/render ${PROJECT_BINARY_DIR}/include)
target_link_libraries(osao_oiio PRIVATE OpenImageIO::OpenImageIO)
set_target_properties(osao_oiio PROPERTIES OUTPUT_NAME osao_oiio)
install(TARGETS osao_oiio LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/osao)
add_dependencies(osao_adaptor osao_oiio)
set_source_files_properties(stream/image_io.cpp PROPERTIES COMPILE_DEFINITIONS
  "OSAO_OIIO_NAME=\"$<TARGET_FILE_NAME:osao_oiio>\";OSAO_LIBDIR=\"${CMAKE_INSTALL_LIBDIR}\";OSAO_OIIO_BUILD_PATH=\"$<TARGET_FILE:osao_oiio>\";OSAO_BUILD_DIR=\"${PROJECT_BINARY_DIR}\"")

# libosao: the renderer and the adaptor. Only the C API (OSAO_API) and the classes marked
# OSAO_EXPORT are visible.
add_library(osao SHARED $<TARGET_OBJECTS:osao_render> $<TARGET_OBJECTS:osao_adaptor>)
add_library(osao::osao ALIAS osao)
generate_export_header(osao EXPORT_FILE_NAME ${PROJECT_BINARY_DIR}/include/osao_export.h)
# GL, GLM and the renderer's headers stay inside: a simulation sees osao.h (and osao.hpp).
target_link_libraries(osao
  PRIVATE glm::glm OpenGL::OpenGL OpenMP::OpenMP_CXX OpenGL::EGL MPI::MPI_C
    PkgConfig::LIBDEFLATE Freetype::Freetype ${CMAKE_DL_LIBS})
target_include_directories(osao
  PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/render>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>)
set_target_properties(osao PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
# Never unmapped once loaded: MPI holds a callback into it while a context is open (api.cpp,
# MPI_Finalize's watch), and LAMMPS may unload its plugins (and so libosao) before MPI_Finalize
# after an ERROR, where the fix's context was never finalized.
target_link_options(osao PRIVATE -Wl,-z,nodelete)
install(TARGETS osao EXPORT osaoTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES include/osao/osao.h include/osao/osao_query.h include/osao/osao_process.h
  include/osao/osao.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/osao)

# What the tools read that needs no renderer (the IMD protocol, LAMMPS data, .gro and PDB files): osao-imd
# links it beside libosao, so it holds none of the renderer's objects.
find_package(Threads REQUIRED)
add_library(osao_plain_tools STATIC tools/imd_client.cpp tools/lammps_data.cpp tools/gro_pdb.cpp)
target_include_directories(osao_plain_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# The replay tool and its particle-file readers: linked by osao-render and the tests, not part
# of libosao.
add_library(osao_tools STATIC tools/particle_file.cpp tools/lammps_dump.cpp tools/xyz_file.cpp
  tools/dump_columns.cpp tools/lammps_binary_dump.cpp tools/md_files.cpp tools/xdr_files.cpp
  tools/dcd_file.cpp
  tools/gzip_input.cpp)
target_include_directories(osao_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
find_package(ZLIB REQUIRED)  # gzip'ed particle files (`dump custom/gz`)
target_link_libraries(osao_tools PUBLIC osao_render osao_plain_tools ZLIB::ZLIB)
add_executable(osao-render tools/osao_render.cpp)
target_link_libraries(osao-render PRIVATE osao_tools osao_adaptor osao_render)
install(TARGETS osao-render RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# osao-imd: a running simulation's IMD stream into an osao stream, through the C API alone.
add_executable(osao-imd tools/osao_imd.cpp)
target_link_libraries(osao-imd PRIVATE osao osao_plain_tools Threads::Threads)
install(TARGETS osao-imd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fortran/CMakeLists.txt)
  add_subdirectory(fortran)
endif()
