# augur-sim: the Simbody two-robot simulator and laser tracker (the reference client).
find_package(Simbody REQUIRED CONFIG PATHS /usr/lib/x86_64-linux-gnu/cmake/simbody)
find_package(CLI11 REQUIRED)

# augur::sim: world, dynamics, sensors, EKF, follower, laser, detector, tracker, episodes, JSONL.
# No DDS here, so tests of physics and tracking link nothing of the network.
add_library(augur_sim STATIC
  src/geometry.cpp
  src/world.cpp
  src/behaviors.cpp
  src/config.cpp
  src/dynamics.cpp
  src/drive.cpp
  src/sensors.cpp
  src/ekf.cpp
  src/pid.cpp
  src/path_follower.cpp
  src/laser.cpp
  src/kalman.cpp
  src/detector.cpp
  src/tracker.cpp
  src/episode.cpp
  src/simulation.cpp
  src/aimless.cpp
  src/identity.cpp
  src/truth_segments.cpp
  src/continuous.cpp
  src/jsonl_writer.cpp
  src/data_files.cpp
  src/progress.cpp)
add_library(augur::sim ALIAS augur_sim)
target_include_directories(augur_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(augur_sim
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE ${Simbody_LIBRARIES})
target_include_directories(augur_sim SYSTEM PRIVATE ${Simbody_INCLUDE_DIR})
target_compile_definitions(augur_sim PRIVATE AUGUR_SIM_SOURCE_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
# Simbody 3.7 on Debian is built without NDEBUG and segfaults in realizeTopology when its headers
# are compiled with it; only the file that includes Simbody gets -UNDEBUG.
# GCC 12 also reports false -Warray-bounds hits inside SimTK::Row/Rotation under -fsanitize=address.
set_source_files_properties(src/dynamics.cpp PROPERTIES COMPILE_OPTIONS "-UNDEBUG;-Wno-array-bounds")
augur_strict_warnings(augur_sim)
augur_unity_build(augur_sim)

# augur::sim_dds: the DDS publisher, separate so that nothing else needs DDS.
add_library(augur_sim_dds STATIC src/dds_publisher.cpp)
add_library(augur::sim_dds ALIAS augur_sim_dds)
target_link_libraries(augur_sim_dds PUBLIC augur::sim augur::dds)
augur_strict_warnings(augur_sim_dds)

# augur::sim_experiment: the paper's experiment through augurd over DDS (it runs the augurd
# executable; it never links the server). The oracle and metrics need only core.
add_library(augur_sim_experiment STATIC
  src/experiment.cpp
  src/experiment_support.cpp
  src/experiment_metrics.cpp
  src/experiment_summary.cpp
  src/sweep.cpp
  src/continuous_experiment.cpp
  src/continuous_metrics.cpp
  src/oracle.cpp
  src/model_set.cpp
  src/render.cpp
  src/daemon_process.cpp)
add_library(augur::sim_experiment ALIAS augur_sim_experiment)
target_link_libraries(augur_sim_experiment PUBLIC augur::sim augur::sim_dds augur::core)
augur_strict_warnings(augur_sim_experiment)
augur_unity_build(augur_sim_experiment)

add_executable(augur-sim main.cpp)
target_link_libraries(augur-sim PRIVATE augur::sim augur::sim_dds augur::sim_experiment CLI11::CLI11)
augur_strict_warnings(augur-sim)

install(TARGETS augur-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES data/behaviors.json data/yard.json DESTINATION ${CMAKE_INSTALL_DATADIR}/augur/simulator/data)
install(PROGRAMS scripts/plot_experiment.py scripts/plot_render.py scripts/plot_continuous.py scripts/plot_sweep.py DESTINATION ${CMAKE_INSTALL_DATADIR}/augur/simulator/scripts)
install(DIRECTORY worlds/ DESTINATION ${CMAKE_INSTALL_DATADIR}/augur/simulator/worlds FILES_MATCHING PATTERN "*.json")
