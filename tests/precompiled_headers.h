// Headers almost every test includes, precompiled once and shared by all test executables (CMakeLists.txt).
// Only third-party and standard headers belong here: project headers change too often.
#pragma once
#include <gtest/gtest.h>
#include <tiny_gltf.h>
#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>
