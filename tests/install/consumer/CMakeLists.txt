# A project outside auvsurvey using the installed library through find_package.
cmake_minimum_required(VERSION 3.22)
project(auvsurvey_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(auvsurvey 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE auvsurvey::auvsurvey)
