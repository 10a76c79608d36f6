// `synet synth`: synthetic negatives for a folder of robot images (see
// apps/vision/synth.h). Writes OUT/images/NAME.png (composites),
// OUT/objects/NAME.png (1 = inserted obstacle) and OUT/masks/NAME.png
// (ground truth: 1 traversable, 0 not, 255 ignore), ready for `synet eval
// --images OUT/images --masks OUT/masks --objects OUT/objects`.
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "cli.h"
#include "commands.h"
#include "frame_source.h"
#include "synth.h"

namespace synet::cli {

namespace {
namespace fs = std::filesystem;

cv::Mat read_mask(const std::string& dir, const fs::path& image) {
  if (dir.empty()) return {};
  for (const char* ext : {".png", ".bmp", ".pgm", ".tif"}) {
    const fs::path p = fs::path(dir) / (image.stem().string() + ext);
    if (fs::exists(p)) return cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
  }
  return {};
}
}  // namespace

int cmd_synth(int argc, char** argv) {
  const std::vector<FlagSpec> flags = {
      {"--images", "", true, false, "folder of robot images"},
      {"--objects", "", true, false, "folder of obstacle cutouts (RGBA PNG, or IMAGE + IMAGE_mask.png)"},
      {"--out", "-o", true, false, "output folder (images/, objects/, masks/ are created)"},
      {"--ground", "", true, false, "folder of ground masks (1 = ground where objects may stand); default: bottom band"},
      {"--labels", "", true, false, "folder of original ground truth to mark the negatives in"},
      {"--seed", "", true, false, "random seed (default 1); the output is a function of it"},
      {"--per-image", "", true, false, "up to this many objects per image (default 2)"},
      {"--band", "", true, false, "ground = bottom fraction of the image without --ground (default 0.45)"},
      {"--seamless", "", false, false, "Poisson blending (cv::seamlessClone) instead of alpha"},
  };
  ParsedArgs args;
  std::string err;
  if (!parse_args(argc, argv, flags, &args, &err)) {
    std::fprintf(stderr, "synet synth: %s (see --help)\n", err.c_str());
    return 2;
  }
  if (args.has("--help")) {
    std::printf("usage: synet synth --images DIR --objects DIR -o OUT [--ground DIR] [--labels DIR] [--seed N]\n\n%s",
                format_flags(flags).c_str());
    return 0;
  }
  if (!args.has("--images") || !args.has("--objects") || !args.has("--out")) {
    std::fprintf(stderr, "synet synth: --images, --objects and --out are required (see --help)\n");
    return 2;
  }
  auto cutouts = app::load_cutouts(args.get("--objects"));
  if (!cutouts.ok()) {
    std::fprintf(stderr, "synet synth: %s\n", cutouts.status().to_string().c_str());
    return 1;
  }
  app::SynthOptions opt;
  if (args.has("--per-image")) opt.per_image = std::max(1, std::atoi(args.get("--per-image").c_str()));
  if (args.has("--band")) opt.band = static_cast<float>(std::atof(args.get("--band").c_str()));
  opt.seamless = args.has("--seamless");
  const unsigned seed = args.has("--seed") ? static_cast<unsigned>(std::stoul(args.get("--seed"))) : 1u;
  const fs::path out(args.get("--out"));
  std::error_code ec;
  for (const char* sub : {"images", "objects", "masks"}) fs::create_directories(out / sub, ec);
  const auto images = app::list_images(args.get("--images"));
  if (images.empty()) {
    std::fprintf(stderr, "synet synth: no images in '%s'\n", args.get("--images").c_str());
    return 1;
  }
  int written = 0, placed = 0, skipped = 0;
  for (size_t i = 0; i < images.size(); ++i) {
    const fs::path p(images[i]);
    const cv::Mat img = cv::imread(images[i], cv::IMREAD_COLOR);
    if (img.empty()) {
      std::fprintf(stderr, "synet synth: skipping unreadable %s\n", images[i].c_str());
      ++skipped;
      continue;
    }
    // One stream per image, so adding an image does not change the others.
    std::mt19937 rng(seed * 1000003u + static_cast<unsigned>(i));
    auto r = app::synthesize(img, read_mask(args.get("--ground"), p), read_mask(args.get("--labels"), p), *cutouts, opt,
                             rng);
    if (!r.ok()) {
      std::fprintf(stderr, "synet synth: skipping %s: %s\n", images[i].c_str(), r.status().message().c_str());
      ++skipped;
      continue;
    }
    const std::string name = p.stem().string() + ".png";
    if (!cv::imwrite((out / "images" / name).string(), r->image) || !cv::imwrite((out / "objects" / name).string(), r->objects) ||
        !cv::imwrite((out / "masks" / name).string(), r->ground_truth)) {
      std::fprintf(stderr, "synet synth: cannot write into '%s'\n", out.string().c_str());
      return 1;
    }
    ++written;
    placed += r->placed;
  }
  std::printf("synet synth: %d images written to %s (%d obstacles placed, %d skipped), seed %u\n", written,
              out.string().c_str(), placed, skipped, seed);
  return written > 0 ? 0 : 1;
}

}  // namespace synet::cli
