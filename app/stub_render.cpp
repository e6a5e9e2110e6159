// Placeholder until the render command lands; the owning change deletes this file.
#include <cstdio>
#include "app/commands.h"
int cw::app::run_render(int, char**) { std::fprintf(stderr, "cagewarp: 'render' is not built yet\n"); return 3; }
