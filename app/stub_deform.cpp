// Placeholder until the deform command lands; the owning change deletes this file.
#include <cstdio>
#include "app/commands.h"
int cw::app::run_deform(int, char**) { std::fprintf(stderr, "cagewarp: 'deform' is not built yet\n"); return 3; }
