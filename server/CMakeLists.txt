# The safenav process, by job. Each folder is its own target; dependencies point one way:
#
#   params <- protocol <- nav <- runtime <- api <- safenav (main.cpp)
#                                       ^-- mission <- safenav-mission
#   security, logging: standalone, used by runtime and api.
#
# docs/architecture.md ("server/ by job") says what lives where.
find_package(nlohmann_json REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LWS REQUIRED IMPORTED_TARGET libwebsockets)

add_subdirectory(security)
add_subdirectory(logging)
add_subdirectory(params)
add_subdirectory(protocol)
add_subdirectory(recording)
add_subdirectory(nav)
add_subdirectory(runtime)
add_subdirectory(api)
add_subdirectory(mission)

add_executable(safenav main.cpp)
target_link_libraries(safenav PRIVATE safenav_api CLI11::CLI11 spdlog::spdlog)
target_compile_definitions(safenav PRIVATE SAFENAV_WEB_ROOT="${CMAKE_SOURCE_DIR}/web")

add_subdirectory(tools)
