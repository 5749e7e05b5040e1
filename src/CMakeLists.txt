# Libraries that need third-party code (yaml-cpp, SUNDIALS) or do I/O; the
# header-only core in include/ must not depend on them.
