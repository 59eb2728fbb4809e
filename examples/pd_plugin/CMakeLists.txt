# A qtune plug-in built against the installed package:
#   cmake -S examples/pd_plugin -B build-plugin -DCMAKE_PREFIX_PATH=<qtune prefix> && cmake --build build-plugin
#   qtune evaluate --plugin build-plugin/pd_plugin.so --params examples/pd_plugin/pd-example.json --scenario s1
cmake_minimum_required(VERSION 3.20)
project(qtune_pd_plugin LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(qtune 0.1 REQUIRED)
qtune_add_plugin(pd_plugin pd_plugin.cc)
