// Head meshes: the built-in procedural head and heads loaded from OBJ files.
#pragma once

#include <string>

#include "core/mesh.h"

namespace tressel::head {

/// Parameters of the built-in head. Units: 1 = 10 cm, centre at ear level on the
/// vertical axis, Y up, face toward +Z, +X the head's left.
struct ProceduralHead {
  int resolution = 128;  ///< latitude bands; longitudes are twice as many
};

/// A star-shaped head (every ray from the origin leaves it exactly once), with
/// brow, eye sockets, nose, lips, chin, cheeks, ears and a neck.
TriMesh make_procedural_head(const ProceduralHead& params);

/// Distance from the origin to the procedural head's surface along unit `dir`.
float procedural_head_radius(const Vec3& dir);

/// Placement of a loaded mesh: p_world = translation + rotation(p * scale).
struct MeshTransform {
  float scale = 1.0f;
  Vec3 rotation_deg{0};
  Vec3 translation{0};
};

/// Checks an OBJ text line by line for what tinyobjloader does not report (it
/// reads a malformed number as 0 and an index out of range without a word;
/// load_obj_text runs the two side by side, the check's error first): no NUL
/// byte; every `v` has 3 finite coordinates within kMaxCoordinate; every
/// index of `f`, `l` and `p` names an existing vertex. Throws InputError
/// "file:line:col: reason".
void check_obj_text(const std::string& path, const std::string& text);

/// Loads an OBJ (quads and n-gons triangulated) and applies `xf`. Bad files throw
/// InputError with "file:line:col: reason"; a vertex that `xf` moves beyond
/// kMaxCoordinate is an error too.
TriMesh load_obj(const std::string& path, const MeshTransform& xf = {});
/// The same from the OBJ's text; `name` stands for the file in messages.
TriMesh load_obj_text(const std::string& text, const std::string& name,
                      const MeshTransform& xf = {});

/// The Lee Perry-Smith head scan built into the binary (head.source "scan"; the file
/// is data/heads/lee_perry_smith.obj, CC-BY 3.0): its OBJ text, and the mesh placed
/// where the scalp expects a head (as scenes/short_hair_scanned.json places the file),
/// then moved by `xf`.
constexpr const char* kScanName = "<built-in scan lee_perry_smith.obj>";
const std::string& scan_obj_text();
TriMesh load_scan(const MeshTransform& xf = {});

/// Applies `xf` to the mesh's positions and recomputes its normals. A vertex
/// moved beyond kMaxCoordinate throws InputError "path: vertex N (x y z) lies
/// beyond the coordinate bound ... after `key`" (the scene key that gave `xf`).
void place_mesh(TriMesh& mesh, const MeshTransform& xf, const std::string& path,
                const std::string& key);

}  // namespace tressel::head
