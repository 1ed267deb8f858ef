# A downstream project using an installed mpc3 (the README's C++ example):
#   cmake -S examples/cpp -B build/example -DCMAKE_PREFIX_PATH=<mpc3 install prefix>
cmake_minimum_required(VERSION 3.20)
project(mpc3_example LANGUAGES CXX)
find_package(mpc3 CONFIG REQUIRED)
add_executable(docking_step main.cpp)
target_link_libraries(docking_step PRIVATE mpc3::mpc3)
