cmake_minimum_required(VERSION 3.22)
project(mnemo VERSION 0.1.0 LANGUAGES CXX)

# C++17: the baseline of Debian 12's toolchain and of fastddsgen 2.3's generated code.
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(MNEMO_BUILD_TESTS "Build the unit, DDS and system tests" ON)
option(MNEMO_WERROR "Treat warnings in mnemo's own code as errors" OFF)

find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs dnn)
find_package(spdlog REQUIRED)
find_package(Protobuf REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)

find_program(MNEMO_FASTDDSGEN fastddsgen REQUIRED)

# Warnings for mnemo's own targets only; generated code (IDL, protobuf) is built without them.
add_library(mnemo_warnings INTERFACE)
add_library(mnemo::warnings ALIAS mnemo_warnings)
target_compile_options(mnemo_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
  -Wno-unused-parameter -Wno-missing-field-initializers $<$<BOOL:${MNEMO_WERROR}>:-Werror>)

# Where the default Fast DDS profiles, configs and data live when running from the build tree.
set(MNEMO_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})

# Install layout (core/paths.h): bin/mnemo, lib/mnemo/<service>, share/mnemo/.
include(GNUInstallDirs)
# Services are private executables: lib/mnemo/ (never multiarch lib/<triplet>/), as Debian keeps them.
set(MNEMO_INSTALL_SERVICEDIR lib/mnemo)

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(services)
add_subdirectory(tools)
add_subdirectory(deploy)

if(MNEMO_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# tools/fuzz: clang with libFuzzer builds the fuzz targets alone (preset "fuzz").
option(MNEMO_LIBFUZZER "Build the libFuzzer targets of tests/fuzz (clang only)" OFF)
if(MNEMO_LIBFUZZER)
  add_subdirectory(tests/fuzz tests-fuzz)
endif()
