// Tangent-space normal maps built from height maps, exactly as in the CS300 course slides
// "Bump Mapping & Normal Mapping" (section I, "Constructing normal maps from height maps"), so
// normal mapping can be compared with bump mapping and displacement of the *same* height field:
//   S(i,j) = (1, 0, a·(H(i+1,j) − H(i−1,j))),  T(i,j) = (0, 1, a·(H(i,j+1) − H(i,j−1))),
//   N = normalize(S × T) = normalize(−a·ΔᵢH, −a·ΔⱼH, 1),  stored as R = 0.5·(Nx + 1), ...
// The differences are NOT halved. i counts columns left to right and j counts rows from the
// BOTTOM of the image upward, so +Y is "up in the image as displayed" (glTF/OpenGL maps).
//
// Matching a bump-mapped surface. Bump mapping displaces P' = P + h·N; on a plane with
// |∂P/∂u| = Lu and |∂P/∂v| = Lv the perturbed normal is ∝ (−h_u/Lu, −h_v/Lv, 1) in the frame
// (T̂, V̂, N), V̂ = ∂P/∂v / Lv pointing toward +v, i.e. DOWN the image. The normal map's frame
// is (T̂, B, N) with bitangent B = −V̂, so there the bump normal reads (−h_u/Lu, +h_v/Lv, 1).
// With h = s·H (H the stored [0,1] height, s the height scale) and a W-pixel-wide map, a
// column step is Δu = 1/W, so ΔᵢH ≈ (2/W)·H_u and the map gives Nx ∝ −a·(2/W)·H_u. Equating
// with −s·H_u/Lu gives
//     a = s·W / (2·Lu).
// A row step up the image is Δv = −1/Hpx, so ΔⱼH ≈ −(2/Hpx)·H_v and Ny ∝ +a·(2/Hpx)·H_v,
// which equals +s·H_v/Lv for a = s·Hpx/(2·Lv): the same `a` when texels are square on the
// surface (W/Lu = Hpx/Lv); otherwise a single `a` can only match one direction.
//
// The error on stretched UVs. `--relief normal` with "normal_map": "image-space" uses this
// formula with Lu = Lv = sqrt(world area / UV area) of the material's meshes, so its slopes are
// Lu_true / L times too strong along u and Lv_true / L along v, and where Lu, Lv vary over the
// mesh no single `a` is right: on a UV sphere (Lu = 2πR·sinθ, Lv = πR, L = 2√π·R) 1.77·sinθ
// along u (1.77x at the equator, fading toward the poles) and 0.89x along v; on a 2×1 plane
// with UVs over [0,1]², 1.41x along u and 0.71x along v. The default, "mesh", bakes against
// each mesh instead (scene/mesh_normal_map.h).
#pragma once
#include <OpenImageIO/imagebuf.h>
#include <relief/plugin.h>

#include <string>

namespace relief {

// The `a` that makes a normal map consistent with bump mapping (derivation above): height
// values H scaled by `heightScale` to scene units, a map `mapWidth` pixels wide, and a
// surface whose world length per unit u is `worldLengthPerU`. For heights already in scene
// units (sampleHeightField) pass heightScale = 1.
inline float normalMapStrengthFor(float heightScale, int mapWidth, float worldLengthPerU) {
  return heightScale * static_cast<float>(mapWidth) / (2.0f * worldLengthPerU);
}

// The slide formula on the first channel of `height` (any pixel type; values used as
// stored). Borders: wrap (periodic) or clamp (edge pixels repeat). Returns a 3-channel
// FLOAT ImageBuf of encoded normals 0.5·(N + 1), same size as `height`.
OIIO::ImageBuf normalMapFromHeight(const OIIO::ImageBuf& height, float a, bool wrap);

// Writes encoded normals (3 channels, values in [0,1]) to `path`; the format comes from the
// extension. bits = 8 or 16 quantise as round((2^bits − 1)·c) (PNG, TIFF); a float format
// (.exr, .hdr) stores the values as floats whatever `bits` is. Written atomically
// (writeEncodedImage): readers never see a half-written map, and a failed write leaves the old
// file. A non-empty `cacheKey` makes it a cache entry: relief:cache_key and relief:checksum
// (textures.h, cacheEntryValid). Throws WriteError when writing fails, InputError for an
// unknown format or a missing folder.
void writeNormalMap(const OIIO::ImageBuf& normals, const std::string& path, int bits,
                    const std::string& cacheKey = "");

// The first image of `path` as floats. Scanline files are read in bands of rows with a stop
// poll between them: a big one takes seconds, and Ctrl-C should not wait for it. Throws
// InputError when it cannot be read.
OIIO::ImageBuf readHeightImage(const std::string& path);

// `relief normalmap`: the normal map of the height image `heightPath` (normalMapFromHeight with
// strength `a`) written to `output` (writeNormalMap). Refuses an output over the input and a
// non-finite `a` (InputError).
void normalMapFileFromHeightFile(const std::string& heightPath, const std::string& output, float a,
                                 int bits, bool wrap);

// Samples h (scene units) at cell centres of a W×H grid: pixel (x, y), y counting rows from
// the TOP, holds h(uv = ((x+0.5)/W, (y+0.5)/H)) filtered over one cell — the same layout as a
// texture lookup, so the result can be fed to normalMapFromHeight as an image.
// 1-channel FLOAT ImageBuf. Rows run in parallel on the calling TBB arena (its thread count).
OIIO::ImageBuf sampleHeightField(const HeightField& height, int width, int heightPx);

// Renders the normal map of `height` at resolution×resolution with strength `a`
// (normalMapFromHeight of sampleHeightField; wrap borders when `wrap`) into the cache folder
// relief/normalmaps/ as a 16-bit PNG named by a hash of the field's identity and the
// parameters, unless a valid one is already there (cacheEntryValid: a truncated, foreign or
// altered entry is rebuilt, with a warning); returns the file's path.
std::string cachedNormalMapFor(const HeightField& height, int resolution, float a,
                               bool wrap = true);

}  // namespace relief
