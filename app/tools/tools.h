#pragma once
// The editor's viewport tools, one file each (app/tools/*.cpp); Editor::Editor registers them.
#include <memory>

#include "app/tools/viewport_tool.h"

namespace cw::app {

class Editor;

std::unique_ptr<ViewportTool> make_cage_handles_tool(Editor& editor);  // select and drag cage handles
std::unique_ptr<ViewportTool> make_pick_pull_tool(Editor& editor);     // pick a mesh vertex, pull it
std::unique_ptr<ViewportTool> make_points_tool(Editor& editor);        // lattice / polyline points
std::unique_ptr<ViewportTool> make_skin_joints_tool(Editor& editor);   // turn skeleton joints
std::unique_ptr<ViewportTool> make_box_select_tool(Editor& editor);    // Ctrl / B + drag: handles in a box

}  // namespace cw::app
