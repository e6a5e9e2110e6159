// Placeholder until the editor command lands; the owning change deletes this file.
#include <cstdio>
#include "app/commands.h"
int cw::app::run_editor(int, char**) { std::fprintf(stderr, "cagewarp: 'editor' is not built yet\n"); return 3; }
