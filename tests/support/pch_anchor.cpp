// Nothing: the object library exists to build the tests' precompiled header (tests/CMakeLists.txt).
