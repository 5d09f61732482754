# A game-side consumer of the installed runtime: find_package(toonbake) and
# link toonbake::runtime, nothing else from the source tree (install_test.sh).
cmake_minimum_required(VERSION 3.25)
project(toonbake_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(toonbake CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE toonbake::runtime)
