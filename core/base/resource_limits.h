#pragma once
// Upper bounds on counts that input files declare rather than contain, so a small file cannot make a
// loader allocate (or loop over) more than any real model needs; the loaders refuse larger counts with
// a cw::Error naming the file before allocating. Counts backed by actual bytes in the file (an OBJ's
// `v` lines, a glTF accessor inside its bufferView) are bounded by the file's size already.
#include <cstddef>

namespace cw {

// Vertices of one loaded mesh (all glTF nodes and primitives together): 16.7 million, about 400 MB of
// double positions; far beyond what an interactive cage deformation binds.
constexpr std::size_t kMaxMeshVertices = std::size_t{1} << 24;

// Elements of glTF accessors without a bufferView (zeros plus sparse substitutions), one accessor or all
// POSITIONs together: nothing in the file backs them, so 65,536 (a sparse-only POSITION is rare; the
// usual sparse accessors are morph targets, which are not read).
constexpr std::size_t kMaxUnbackedElements = std::size_t{1} << 16;

}  // namespace cw
