// The target that builds tests/precompiled_headers.h once for every test executable.
