#pragma once
// Editor scripts: one command per line, run by `cagewarp ... --script FILE` through the same
// History/EditCommand mechanism the UI uses, with real frames rendered between lines.
// Blank lines and lines starting with '#' are ignored. Paths are relative to the working directory.
//   select I [I ...]            select cage vertices (replaces the selection)
//   select-add I [I ...]        add to the selection
//   select-none
//   select-box X0 Y0 X1 Y1      box-select handles inside the rectangle (window pixels, top-left origin)
//   click X Y [shift]           pick the front-most handle near a pixel, like a mouse click
//   click-handle I              click where handle I is drawn (picking test without knowing pixels)
//   drag DX DY DZ               move the selection by a world-space vector (one undo step)
//   drag-screen DX DY           move the selection in the view plane by a pixel delta (one undo step)
//   set-position I X Y Z        place one handle
//   reset-pose | undo | redo
//   method NAME                 bary | mvc | mvc2d | hc | gc (waits for the bind)
//   box-cage N                  replace the cage by a box cage with N subdivisions
//   generate-cage N [OFFSET] [auto|x|y|z|none]
//                               replace the cage by an automatic cage (core/geometry/cage_generation.h) of
//                               at most N triangles, OFFSET the clearance as a fraction of the mesh's diagonal
//                               (default 0 = automatic), symmetry default auto; runs on the editor's worker
//                               (frames are drawn meanwhile), then is accepted as one undo step
//   open PATH                   open a scene (.json) or a mesh (at once; `request open PATH` asks first)
//   load-cage PATH | load-pose PATH
//   camera YAW PITCH [DISTANCE] orbit camera angles in degrees
//   frame-all | frame-selection
//   heatmap on|off              show the first selected handle's weights
//   materials on|off            the mesh's own materials (default on) or clay shading
//   export PATH                 deformed mesh (.glb, .gltf or .obj)
//   export-animation PATH       the timeline as morph targets (.glb or .gltf)
//   export-animation-skin K PATH  the cage-pose timeline as a skin with K = 4 or 8 fitted influences
//   screenshot PATH             the whole window as PNG
//   save-scene PATH
//   wait N                      render N frames (at most 100000)
//   expect-selected N           fail unless exactly N handles are selected (for tests)
//   check-gpu                   fail unless the GPU-deformed positions equal the CPU W*C (export)
//   add-deformer TYPE [K=V ...] twist | taper | bend | lattice, appended to the stack (after the cage);
//                               values: numbers, true/false, x,y,z vectors, names (axis=z profile=linear
//                               dims=4,4,4 interpolation=bernstein); unset fields get fitted defaults
//   set-param I KEY VALUE       one field of deformer I (README's 'Deformer stack files')
//   toggle-deformer I | remove-deformer I | move-deformer FROM TO | expect-deformers N
//   tool cage|skin|pull|lattice the viewport's left-drag tool
//   pick V | pick-at X Y        pick-and-pull: choose mesh vertex V (or ray-pick under a window pixel)
//   pull DX DY DZ               pull the picked vertex by a world vector (one undo step)
//   set-falloff N K             rings n and exponent k of the next pull
//   falloff-euclidean R         distance falloff with radius R (0 = back to rings)
//   move-lattice-point [E] P DX DY DZ   drag lattice point P (of stack entry E, default the last lattice)
//   key-pose [T]                key the current cage pose at time T (default: the current time)
//   key-param E FIELD [T]       key the current value of stack entry E's numeric FIELD
//   delete-key [T]              delete every track's key at T
//   time T | play | pause | fps N | loop on|off   playback (scripts advance 1/fps per frame)
//   expect-time T
//   compare [original] M [M ...] | compare off   side-by-side panels (at most 3), one camera
//   view-2d on|off              2D view: looking down -z, near-orthographic, pan instead of orbit
//   bone-chain N [power=P] [smoothing=S] [start=x,y,z] [end=x,y,z]
//                               Skin tool: N bones (1..32), by default along the mesh's longest bounding-box
//                               axis; weights w ∝ (d + eps)^-P with S smoothing rounds. Replaces the cage as
//                               the control source (reset-pose and key-pose then act on the skeleton)
//   remove-skeleton             back to the cage
//   select-joint J | click-joint J | expect-joint J   select joint J (click-joint: where it is drawn)
//   pose-joint J AX AY AZ DEG   joint J's local rotation as axis and degrees (absolute)
//   drag-joint J DX DY          press on joint J, drag the mouse to its drawn tip + (DX, DY) pixels: the
//                               joint turns about the view axis so the tip follows (one undo step)
//   autosave SECONDS            autosave after SECONDS idle after a change (0 = off; --autosave on the command line)
//   wait-autosave               render frames until the current state is in the recovery file (app/recovery_files.h)
//   simulate-crash              the process kills itself with SIGKILL (no clean-up: the recovery file stays)
//   restore-session | discard-session   answer the crash-recovery offer (fails when nothing is offered)
//   expect-recovery offered|none
//   close-window                the window's close button (asks first when there are unsaved changes)
//   request quit|new|open PATH  as File > Quit / New / Open would: asks Save / Discard / Cancel when modified
//   answer save|discard|cancel  answer that prompt; expect-prompt yes|no; expect-modified yes|no (and the title)
//   mouse-gesture X0 Y0 X1 Y1 [shift|ctrl]   left press at (X0, Y0), four moves to (X1, Y1) and release,
//                               queued as GLFW delivers them and handled within one frame (window pixels)
//   drag-handle-gesture I DX DY the same from where handle I is drawn, by (DX, DY) pixels
//   drag-handle-frames I DX DY N  press on handle I, move by (DX, DY) pixels over N frames (one move
//                               each), release; prints "drag-frames-ms median M min A max B release R
//                               (N frames, K moved); passes: deform D normals N mesh M overlays O" (work
//                               times in ms, passes timed with glFinish; K = frames that moved the handle)
//   print-frame-ms              prints the last frame's work time ("frame-ms T")
//   rotate AX AY AZ DEG         turn the selection (Cage tool: handles; Points tool: the point) about its
//                               centroid (or the active point, `pivot active`) around the world axis
//                               (AX, AY, AZ) by DEG degrees (one undo step); soft selection and mirror apply
//   scale S | scale SX SY SZ    scale the selection about its centroid (world axes); one undo step
//   soft-select N K | soft-select off   proportional editing: a point r polygon edges from the nearest
//                               selected one moves by S(r) (core/deformers/soft_selection.h) times the
//                               motion; applies to drag, rotate, scale and the G/R/S transforms
//   soft-select-euclidean R K   the same with t = distance / R instead of r / (N+1)
//   mirror x|y|z|off            mirror editing across the rest cage's bounding-box centre plane
//   expect-mirror-partners N    fail unless N points have a mirror partner (on-plane points count)
//   pivot centroid|active       the transforms' pivot: the centroid, or the last selected point
//   select-linked | grow | shrink | select-invert   handle selection over the cage's polygon edges
//   lock | unlock               lock the selected handles (they keep their positions through drags and
//                               transforms, soft selection and mirror included) | unlock every handle
//   hide | unhide               hide the selected handles (not drawn, picked or selected; they stay put
//                               but still deform the mesh) | show every hidden one again, selected
//   transform grab|rotate|scale the modal G / R / S transform, as the keys start it (mouse at the window
//                               centre); then transform-axis x|y|z (X / Y / Z keys; twice = local),
//                               transform-type NUMBER (typed digits), transform-mouse DX DY (the mouse
//                               that many pixels from where it started), transform-wheel STEPS (soft
//                               selection rings), transform-confirm (Enter) or transform-cancel (Esc)
//   quit                        exit at once (no prompt)
#include <string>
#include <vector>

namespace cw::app {

struct ScriptCommand {
  int line = 0;                    // 1-based line in the script file
  std::string verb;                // as listed above
  std::vector<double> numbers;     // numeric arguments
  std::string text;                // path / method name / on|off / "shift"
};

// Reads and validates the whole script before anything runs; throws cw::Error("FILE:LINE", problem)
// for an unknown command or wrong arguments.
std::vector<ScriptCommand> parse_script(const std::string& path);
std::vector<ScriptCommand> parse_script_text(const std::string& text, const std::string& path);

}  // namespace cw::app
