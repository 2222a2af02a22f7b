# quadsight_vtp: `export --vtp`, the trajectories as VTK XML PolyData for ParaView, written with
# VTK's own writer. Outside core (core includes nothing of VTK); built with the UI build.
find_package(MPI QUIET COMPONENTS C)
if(NOT TARGET MPI::MPI_C)
  add_library(MPI::MPI_C INTERFACE IMPORTED)
endif()
find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel IOXML)
add_library(quadsight_vtp STATIC vtp_export.cpp)
target_link_libraries(quadsight_vtp PUBLIC quadsight_core VTK::CommonCore VTK::CommonDataModel VTK::IOXML PRIVATE
                      quadsight_warnings)
