// clps-integrate: a surface from a normal map (docs/integration.md): the depth as .npy and 16-bit
// PNG, a shaded picture of it and a PLY mesh. The normal map is a .npy (float32 [H][W][3], what
// clps-infer writes), a MAT file like DiLiGenT's Normal_gt.mat (with --mask), or a normal-map
// picture (8- or 16-bit RGB = (n + 1) / 2, conventions.md).
// Everything is read and integrated before the output folder is created; the files are written in
// one step (writeOutputFiles).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <iostream>

#include "clps/cli/app.hpp"
#include "clps/ps/dataset_io.hpp"
#include "clps/ps/outputs.hpp"
#include "clps/ps/surface_outputs.hpp"
#include "surface_options.hpp"

namespace fs = std::filesystem;
using namespace clps;

namespace {

// The normals [H][W][3] of a .npy, a MAT file (Normal_gt.mat: its size from the mask) or a
// normal-map picture; pixels of (near) zero length are unknown.
std::vector<float> readNormals(const fs::path& path, const std::string& maskFile, int& width, int& height) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });  // .NPY too
  if (ext == ".mat") {
    if (maskFile.empty()) throw ps::InputError(path.string() + ": a MAT file needs --mask (its size)");
    const ps::FloatImage m = ps::readImage(maskFile);
    width = m.width, height = m.height;
    return ps::readNormalsMat(path, width, height);
  }
  if (ext == ".npy") {
    std::vector<size_t> shape;
    std::vector<float> n = ps::readNpy(path, shape);
    if (shape.size() != 3 || shape[2] != 3 || shape[0] == 0 || shape[1] == 0 || shape[0] > 1 << 20 || shape[1] > 1 << 20)
      throw ps::InputError(path.string() + ": expected a [height][width][3] array of normals");
    height = static_cast<int>(shape[0]), width = static_cast<int>(shape[1]);
    for (size_t i = 0; i < n.size(); ++i)
      if (!std::isfinite(n[i])) n[i] = 0;  // NaN marks no estimate as well
    return n;
  }
  const ps::FloatImage im = ps::readImage(path);
  if (im.channels != 3) throw ps::InputError(path.string() + ": a normal-map picture must be RGB");
  width = im.width, height = im.height;
  std::vector<float> n(im.data.size());
  for (size_t p = 0; p < n.size() / 3; ++p) {
    const bool black = im.data[3 * p] == 0 && im.data[3 * p + 1] == 0 && im.data[3 * p + 2] == 0;  // outside
    for (int c = 0; c < 3; ++c) n[3 * p + c] = black ? 0.0f : 2 * im.data[3 * p + c] - 1;
  }
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Integrate a normal map into a depth map and a mesh"};
  std::string input, output, maskFile;
  cli::SurfaceOptions surface;
  app.add_option("normals", input, "normal map: .npy float32 [H][W][3] (clps-infer's normal.npy), Normal_gt.mat (with --mask) or an RGB normal-map picture")
      ->required();
  app.add_option("-o,--output", output, "output folder (created; existing files of the same names are replaced)")->required();
  app.add_option("--mask", maskFile, "mask image (non-zero = integrate; default: the pixels with a normal)");
  cli::addSurfaceOptions(app, surface);
  return cli::run(app, argc, argv, [&] {
    const ps::IntegrationOptions options = cli::integrationOptions(surface);
    int w = 0, h = 0;
    const std::vector<float> normals = readNormals(input, maskFile, w, h);
    std::vector<uint8_t> mask(static_cast<size_t>(w) * h, 1);
    if (!maskFile.empty()) mask = ps::readMask(maskFile, w, h);
    const ps::Surface s = ps::integrateNormals(normals, mask, w, h, options);
    const fs::path out(output);
    const auto j = ps::writeSurfaceFiles(out, s, options, normals, {}, true, surface.shadedYaw);
    std::cout << input << ": " << j["pixels"] << " pixels in " << s.components << " component(s), " << j["method"].get<std::string>()
              << " integration in " << s.seconds << " s (" << s.iterations << " solves); mesh " << j["mesh"]["vertices"]
              << " vertices, " << j["mesh"]["faces"] << " faces; written to " << out.string() << std::endl;
    return 0;
  });
}
