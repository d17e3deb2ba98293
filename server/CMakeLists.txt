# The bus library (server/bus: used by the server and the clients alike) and servotuned with its
# worker (server/src, server/worker; DESIGN.md §5-6).
add_subdirectory(bus)
add_subdirectory(src)
