# Device transports that cannot live in core (README: Layers): they include hidapi or speak raw
# V4L2 ioctls. Always built, also headless; the app links them to fill the device lists and to
# open the pan-tilt controller, core only sees the interfaces of core/hw.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HIDAPI REQUIRED IMPORTED_TARGET hidapi-hidraw)  # libhidapi-dev (scripts/install-deps.sh)

# hidapi's hidraw backend: HidapiTransport, HidapiConnector, ListHidDevices.
add_library(quadsight_hidapi STATIC hidapi_transport.cpp hidapi_transport.h)
target_include_directories(quadsight_hidapi PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
# quadsight_hw holds the interfaces it implements (hid_transport.h, device_info.h) and the layers
# below; the whole quadsight_core (sim, record) is not needed here.
target_link_libraries(quadsight_hidapi PUBLIC quadsight_hw PRIVATE PkgConfig::HIDAPI quadsight_warnings)
set_target_properties(quadsight_hidapi PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Raw V4L2 queries: ListCameras.
add_library(quadsight_v4l2 STATIC v4l2_devices.cpp v4l2_devices.h)
target_include_directories(quadsight_v4l2 PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(quadsight_v4l2 PUBLIC quadsight_hw PRIVATE quadsight_warnings)
set_target_properties(quadsight_v4l2 PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Every frame source of the programs (the CLI and the GUI) and the device lists.
add_library(quadsight_station_sources STATIC station_sources.cpp station_sources.h)
target_include_directories(quadsight_station_sources PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(quadsight_station_sources PUBLIC quadsight_core quadsight_hidapi quadsight_v4l2
                      PRIVATE quadsight_warnings)
