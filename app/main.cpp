// cagewarp: interactive editor and batch commands for interpolation-based mesh deformation.
#include <cstdio>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>

#include "app/commands.h"
#include "core/base/error.h"
#include "core/weights/huge_pages.h"

static void print_usage() {
  std::printf(
      "usage: cagewarp [MESH [--cage CAGE] | SCENE.json]    open the editor (default scene without arguments)\n"
      "       cagewarp deform MESH --cage CAGE --pose POSED --coords METHOD -o OUT\n"
      "       cagewarp render [SCENE.json | MESH --cage CAGE --pose POSED] -o shot.png [--size WxH]\n"
      "       cagewarp export-anim SCENE.json -o out.glb [--fps N] [--frames A:B]\n"
      "       cagewarp cage MESH -o CAGE.obj [--faces N] [--offset D] [--symmetry auto|x|y|z|none]\n"
      "run `cagewarp COMMAND --help` for a command's options\n");
}

int main(int argc, char** argv) {
#if defined(__GLIBC__)
  // Buffers of a few MB are made and dropped per block of rows (streamed binds, per-thread scratch):
  // by default glibc maps each one fresh (or trims it back to the kernel) and every use page-faults
  // it in again. Keep them in the heap for reuse instead.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  // The first 30 MB of heap on transparent huge pages: on the development VM a first touch of a fresh
  // 4 KiB page costs several microseconds (16 MB: ~100 ms in 4 KiB pages, ~6 ms in huge pages), and
  // reading the default scene's mesh took 15 ms less CPU with it (perf stat). A block just below the
  // mmap threshold grows the heap, gets the advice and is freed back into it (below the trim
  // threshold, so it stays); huge pages are only backed where used.
  constexpr size_t kHugePageHeap = size_t(30) << 20;
  if (void* block = std::malloc(kHugePageHeap)) {
    cw::advise_huge_pages(block, kHugePageHeap);
    std::free(block);
  }
#endif
  try {
    if (argc >= 2) {
      const std::string cmd = argv[1];
      if (cmd == "deform") return cw::app::run_deform(argc - 2, argv + 2);
      if (cmd == "render") return cw::app::run_render(argc - 2, argv + 2);
      if (cmd == "export-anim") return cw::app::run_export_anim(argc - 2, argv + 2);
      if (cmd == "cage") return cw::app::run_cage(argc - 2, argv + 2);
      if (cmd == "--help" || cmd == "-h" || cmd == "help") {
        print_usage();
        return 0;
      }
    }
    return cw::app::run_editor(argc - 1, argv + 1);
  } catch (const cw::Error& e) {
    std::fprintf(stderr, "cagewarp: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cagewarp: internal error: %s\n", e.what());
    return 2;
  }
}
