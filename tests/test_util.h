// Shared helpers for toonbake's tests: where the third-party assets are, and
// small builders for hand-made hostile documents.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "scene/scene.h"

namespace toonbake::test {

// ../shared/assets, or empty when it is not there.
std::filesystem::path assetsDir();
// Every .gltf/.glb/.vrm under dir, sorted.
std::vector<std::filesystem::path> findAssets(const std::filesystem::path& dir);

// A GLB container around JSON text and an optional BIN payload.
std::vector<uint8_t> makeGlb(const std::string& json, const std::vector<uint8_t>& bin);

// A fresh empty directory under the build tree's test-output folder.
std::filesystem::path freshDir(const std::string& name);

void writeBytes(const std::filesystem::path& path, const std::vector<uint8_t>& bytes);
void writeText(const std::filesystem::path& path, const std::string& text);
std::vector<uint8_t> readBytes(const std::filesystem::path& path);

// Runs a shell command, returns its exit status and captures stderr+stdout.
int runCommand(const std::string& command, std::string* output = nullptr);

}  // namespace toonbake::test
