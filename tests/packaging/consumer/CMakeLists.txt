# A tiny user of rotkit, built by the packaging tests two ways: against an
# installed tree (find_package) and with rotkit as a subdirectory.
cmake_minimum_required(VERSION 3.21)
project(rotkit_consumer LANGUAGES CXX)

option(CONSUMER_VIA_SUBDIRECTORY "Use rotkit through add_subdirectory" OFF)
option(CONSUMER_WITH_OPENCV "Also use the opencv and image_record components, and the precompiled mode" OFF)

if(CONSUMER_VIA_SUBDIRECTORY)
  add_subdirectory("${ROTKIT_SOURCE_DIR}" rotkit)
elseif(CONSUMER_WITH_OPENCV)
  find_package(rotkit 0.1 REQUIRED COMPONENTS precompiled opencv image_record)
else()
  find_package(rotkit 0.1 REQUIRED)
endif()

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE rotkit::rotkit rotkit::legoland)
if(CONSUMER_WITH_OPENCV)
  target_link_libraries(consumer PRIVATE rotkit::opencv rotkit::image_record rotkit::legoland_precompiled)
  target_compile_definitions(consumer PRIVATE CONSUMER_WITH_OPENCV)
endif()
