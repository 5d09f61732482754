// A glTF document's JSON, parsed with its top-level members in parallel.
//
// Why: parsing is a large file's longest serial step (31 ms of a 0.39 s
// bake of the fixture at scale 10), and a glTF document is one object whose
// few members (accessors, nodes, meshes, ...) hold nearly all of it. A scan
// finds where each top-level member's value starts and ends (strings and
// nesting respected); the values are parsed on their own and put in the
// root in document order, which is what parsing the whole text gives
// (a repeated key keeps its first place and its last value).
//
// Anything the scan does not expect (not an object, an escape in a
// top-level key, a stray character) and any value that fails to parse fall
// back to parsing the whole text at once, so an invalid document throws
// exactly the Json::exception, message and position included, that
// Json::parse would.
#pragma once

#include <string_view>

#include "scene/scene.h"

namespace toonbake {

// threads: scene/parallel_for.h's convention; the result is the same for any count.
Json parseJsonDocument(std::string_view text, int threads);

}  // namespace toonbake
