# A simulation code's view of osao: find the installed package, link osao::osao, render.
cmake_minimum_required(VERSION 3.20)
project(osao_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(osao REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE osao::osao)
