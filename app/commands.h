#pragma once
// Sub-commands of the cagewarp executable. Each takes the arguments after its name and returns the
// process exit code; errors are reported as one line on stderr.
namespace cw::app {
int run_deform(int argc, char** argv);  // cagewarp deform ...   (cli_deform.cpp)
int run_render(int argc, char** argv);  // cagewarp render ...   (cli_render.cpp)
int run_editor(int argc, char** argv);  // cagewarp [MESH|SCENE] (editor.cpp)
int run_export_anim(int argc, char** argv);  // cagewarp export-anim ...  (cli_export_anim.cpp)
int run_cage(int argc, char** argv);         // cagewarp cage ...  (cli_cage.cpp)
}  // namespace cw::app
