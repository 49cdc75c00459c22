# Each service: <name>_core (plain C++, no DDS), DDS adapters, a thin main.
add_subdirectory(camera_source)
add_subdirectory(memory)
add_subdirectory(planner)
add_subdirectory(feedback)
add_subdirectory(trainer)
add_subdirectory(detector)
