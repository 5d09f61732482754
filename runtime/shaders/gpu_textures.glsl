// GPU-driven textured pipelines: every texture of the scene in one array.
// lavapipe has no shaderSampledImageArrayDynamicIndexing, so the entry is
// chosen by a switch whose cases index with constants (legal without it).
// The entry is the same for a whole draw (one material per indirect draw),
// so the implicit derivatives stay those of uniform control flow in practice.
// TEXTURE_COUNT (specialization constant 5: the scene's entries) lets the
// compiler drop the cases no entry reaches: llvmpipe pays for every case left.
layout(constant_id = 5) const uint TEXTURE_COUNT = GPU_MAX_TEXTURES;
layout(set = 1, binding = 0) uniform sampler2D gpuTextures[GPU_MAX_TEXTURES];

vec4 sampleTexture(uint entry, vec2 uv) {
  switch (entry) {
    case 0u: if (0u < TEXTURE_COUNT) return texture(gpuTextures[0], uv); break;
    case 1u: if (1u < TEXTURE_COUNT) return texture(gpuTextures[1], uv); break;
    case 2u: if (2u < TEXTURE_COUNT) return texture(gpuTextures[2], uv); break;
    case 3u: if (3u < TEXTURE_COUNT) return texture(gpuTextures[3], uv); break;
    case 4u: if (4u < TEXTURE_COUNT) return texture(gpuTextures[4], uv); break;
    case 5u: if (5u < TEXTURE_COUNT) return texture(gpuTextures[5], uv); break;
    case 6u: if (6u < TEXTURE_COUNT) return texture(gpuTextures[6], uv); break;
    case 7u: if (7u < TEXTURE_COUNT) return texture(gpuTextures[7], uv); break;
    case 8u: if (8u < TEXTURE_COUNT) return texture(gpuTextures[8], uv); break;
    case 9u: if (9u < TEXTURE_COUNT) return texture(gpuTextures[9], uv); break;
    case 10u: if (10u < TEXTURE_COUNT) return texture(gpuTextures[10], uv); break;
    case 11u: if (11u < TEXTURE_COUNT) return texture(gpuTextures[11], uv); break;
    case 12u: if (12u < TEXTURE_COUNT) return texture(gpuTextures[12], uv); break;
    case 13u: if (13u < TEXTURE_COUNT) return texture(gpuTextures[13], uv); break;
    case 14u: if (14u < TEXTURE_COUNT) return texture(gpuTextures[14], uv); break;
    case 15u: if (15u < TEXTURE_COUNT) return texture(gpuTextures[15], uv); break;
    case 16u: if (16u < TEXTURE_COUNT) return texture(gpuTextures[16], uv); break;
    case 17u: if (17u < TEXTURE_COUNT) return texture(gpuTextures[17], uv); break;
    case 18u: if (18u < TEXTURE_COUNT) return texture(gpuTextures[18], uv); break;
    case 19u: if (19u < TEXTURE_COUNT) return texture(gpuTextures[19], uv); break;
    case 20u: if (20u < TEXTURE_COUNT) return texture(gpuTextures[20], uv); break;
    case 21u: if (21u < TEXTURE_COUNT) return texture(gpuTextures[21], uv); break;
    case 22u: if (22u < TEXTURE_COUNT) return texture(gpuTextures[22], uv); break;
    case 23u: if (23u < TEXTURE_COUNT) return texture(gpuTextures[23], uv); break;
  }
  return vec4(1.0);
}
