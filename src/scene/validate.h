// Cross-reference checks of a parsed scene: the files it names, the layout
// against the subdivision and NoHair groups before any modeling; the style's
// group names against the scalp's groups before styling. Every problem is
// reported at its key's file:line:col, like the reader's own.
#pragma once

#include <string>
#include <vector>

#include "scene/scene.h"

namespace tressel::scene {

/// The smallest subdivision (>= n) at which the built-in layout is valid: every
/// group a non-empty range inside the grid, no two groups sharing a cell.
int default_layout_min_subdivisions(int n = 1);

/// Every problem found before modeling, each "file:line:col: /key/path: what":
/// files that must exist (head, hair, scalp OBJ), a scalp OBJ without groups,
/// the layout against the subdivision, NoHair group names against the layout.
std::vector<std::string> validation_problems(const Scene& scene);

/// Throws InputError listing validation_problems(scene), if there are any.
void validate(const Scene& scene);

/// Checks every group name the style uses (group settings, whorls, partings,
/// lifts, cuts, sideburns, tip curls) against the scalp's `groups`, once the
/// scalp is built (so that its own problems with group shapes come first);
/// throws InputError with each problem located.
void validate_style_names(const Scene& scene, const std::vector<std::string>& groups);

/// Prefixes each "module: /key/path..." problem (found while modeling) with the
/// key's location in the scene file.
std::vector<std::string> locate(const Scene& scene, const std::vector<std::string>& problems);

}  // namespace tressel::scene
