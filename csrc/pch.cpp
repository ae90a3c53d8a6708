// Translation unit that carries the shared precompiled header (cmake/FslamTargets.cmake).
