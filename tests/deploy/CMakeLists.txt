# A firmware-side project: it knows nothing of quadtune's sources, only the installed package.
cmake_minimum_required(VERSION 3.20)
project(quadtune_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(quadtune 0.1 REQUIRED CONFIG)
add_executable(fly_gain_set fly_gain_set.cc)
target_link_libraries(fly_gain_set PRIVATE quadtune::runtime)
