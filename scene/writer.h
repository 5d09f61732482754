// Scene → glTF 2.0, as GLB or as .gltf + .bin.
//
// Deterministic: the same Scene and options give byte-identical output (fixed
// key order, no timestamps, no hash-order iteration). Properties equal to their
// glTF default are omitted. Geometry is written as FLOAT or in the integer
// encoding its Attribute names (JOINTS_n as unsigned byte/short), equal vertex
// streams once, vertex views of one element size packed into one, in a single
// buffer; images are always embedded through bufferViews.
// extensionsUsed / extensionsRequired are recomputed from what is written.
//
// Refuses (AssetError): accessors with no elements, component counts with no
// glTF accessor type, JOINTS values outside 0..65535, images with neither data
// nor uri or whose MIME type cannot be determined, and Draco failures.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "scene/scene.h"

namespace toonbake {

enum class OutputFormat { Glb, Gltf };

// ".gltf" (any letter case) → Gltf, anything else → Glb.
OutputFormat outputFormatForPath(const std::filesystem::path& path);

struct WriteOptions {
  bool draco = false;  // KHR_draco_mesh_compression for triangle primitives without morph targets
  int dracoPositionBits = 14, dracoNormalBits = 10, dracoTexcoordBits = 12, dracoColorBits = 8,
      dracoGenericBits = 12;  // <= 0: no quantization for that attribute type
  int dracoSpeed = 3;         // 0 slowest/best .. 10 fastest (encoding and decoding speed)
  std::string generator;      // asset.generator; empty → "toonbake " TOONBAKE_VERSION
  // EXT_meshopt_compression (required when written): vertex-attribute views
  // with meshopt's attribute codec, index views with its triangle (or index
  // sequence) codec; the decoded bytes are exactly what would be written
  // without it. No filters (they would change the values).
  bool meshoptCompression = false;
  // WrittenAsset::sha256 of each file written (what the batch cache records);
  // off, the bytes are not hashed (a fifth of a large --no-lod bake's write).
  bool hashFiles = false;
  // Threads that encode the primitives' streams (parallel_for.h's convention;
  // the output is the same for any count).
  int threads = 0;
};

struct EncodedAsset {
  std::vector<uint8_t> document;  // the .glb file, or the .gltf JSON text
  std::vector<uint8_t> bin;       // the .bin file for Gltf; always empty for Glb
};

// Pure and deterministic. binFileName is the buffer uri for Gltf (percent-
// encoded here), ignored for Glb. Throws AssetError("", pointer, message).
EncodedAsset encodeAsset(const Scene& scene, OutputFormat format, const std::string& binFileName,
                         const WriteOptions& options);

// Format from the extension. Atomic: each file goes to a mkstemp temporary in
// the target directory, is fsynced and renamed; for .gltf the <stem>.bin is
// renamed first (only when there is binary data). On failure no output file
// and no temporary file remain. Throws AssetError(outPath, pointer, message).
// What writeAsset put on disk: the files (the .gltf before its .bin) and the
// extension lists it declared, so callers need not read the output back.
struct WrittenAsset {
  std::vector<std::filesystem::path> files;
  std::vector<std::string> sha256;  // of each file's bytes as written (hex), when WriteOptions::hashFiles
  std::vector<std::string> extensionsUsed, extensionsRequired;
};
WrittenAsset writeAsset(const Scene& scene, const std::filesystem::path& outPath, const WriteOptions& options);

}  // namespace toonbake
