#pragma once
// The default scene for the benchmarks, loaded once: the creature mesh (assets/creature.obj), its
// cage and posed cage, the cage's triangles, and the midpoint-subdivided (~91k-vertex) mesh
// positions. ok = false, with a message on stderr, when the assets are missing.
#include <Eigen/Core>
#include <cstdio>
#include <exception>

#include "core/geometry/mesh.h"
#include "core/io/obj_io.h"
#include "core/base/resources.h"
#include "tests/test_meshes.h"

namespace cw_bench {

struct BenchScene {
  cw::Mesh mesh, cage, posed;
  Eigen::MatrixXi cage_triangles;
  Eigen::MatrixXd V100k;
  bool ok = false;
};

inline const BenchScene& bench_scene() {
  static const BenchScene s = [] {
    BenchScene sc;
    try {
      sc.mesh = cw::read_obj(cw::resource_path("assets/creature.obj"));
      sc.cage = cw::read_obj(cw::resource_path("assets/creature_cage.obj"));
      sc.posed = cw::read_obj(cw::resource_path("assets/creature_cage_posed.obj"));
      sc.cage_triangles = cw::triangulate(sc.cage.F);
      sc.V100k = cw_test::midpoint_subdivided_vertices(sc.mesh.V, cw::triangulate(sc.mesh.F));
      sc.ok = true;
      std::fprintf(stderr, "scene: %d vertices (%d subdivided), cage %d vertices / %d triangles\n",
                   static_cast<int>(sc.mesh.V.rows()), static_cast<int>(sc.V100k.rows()),
                   static_cast<int>(sc.cage.V.rows()), static_cast<int>(sc.cage_triangles.rows()));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "default scene unavailable: %s\n", e.what());
    }
    return sc;
  }();
  return s;
}

}  // namespace cw_bench
