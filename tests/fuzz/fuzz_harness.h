#pragma once
// Shared by the libFuzzer targets (tests/fuzz/fuzz_*.cpp): a private scratch folder holding each input
// as a file (the targets call the loaders by path, as the program does) next to a small mesh, cage and
// posed cage that scene and stack inputs may name, and the rule every target checks: an input gives a
// result or a cw::Error; any other exception is a finding (abort, so libFuzzer saves the input), as are
// crashes and sanitizer reports.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <string>

#include "core/base/error.h"

namespace cw::fuzz {

// A closed unit cube cage (quads, outward), its posed copy and a mesh of 8 points inside it.
inline const char* const kCageObj =
    "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n"
    "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
inline const char* const kPosedCageObj =
    "v -1 -1 -1\nv 1 -1 -1\nv 1.5 1.2 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1.5 1.2 1.3\nv -1 1 1\n"
    "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
inline const char* const kMeshObj =
    "v -0.5 -0.5 -0.5\nv 0.5 -0.5 -0.5\nv 0.5 0.5 -0.5\nv -0.5 0.5 -0.5\n"
    "v -0.5 -0.5 0.5\nv 0.5 -0.5 0.5\nv 0.5 0.5 0.5\nv -0.5 0.5 0.5\n"
    "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";

inline void write_text(const std::string& path, const char* data, size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(data, static_cast<std::streamsize>(size));
  if (!out) {
    std::fprintf(stderr, "fuzz: cannot write %s\n", path.c_str());
    std::abort();
  }
}

// The scratch folder (made once per process, under $TMPDIR), with mesh.obj, cage.obj, cage_posed.obj.
inline const std::string& scratch_dir() {
  static const std::string dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/cagewarp-fuzz-XXXXXX";
    if (!mkdtemp(pattern.data())) {
      std::perror("fuzz: mkdtemp");
      std::abort();
    }
    const std::string d = pattern;
    const auto put = [&](const char* name, const char* text) { write_text(d + "/" + name, text, std::strlen(text)); };
    put("mesh.obj", kMeshObj);
    put("cage.obj", kCageObj);
    put("cage_posed.obj", kPosedCageObj);
    return d;
  }();
  return dir;
}

// Writes the input to scratch_dir()/name and returns that path.
inline std::string write_input(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = scratch_dir() + "/" + name;
  write_text(path, reinterpret_cast<const char*>(data), size);
  return path;
}

// Runs one input: a result or a cw::Error is fine; any other exception aborts (a finding).
template <class Body>
int expect_result_or_error(const Body& body) {
  try {
    body();
  } catch (const cw::Error&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz: exception other than cw::Error: %s\n", e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "fuzz: exception other than cw::Error (not a std::exception)\n");
    std::abort();
  }
  return 0;
}

}  // namespace cw::fuzz
