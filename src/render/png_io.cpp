// PNG files of the snapshots (libpng's simplified API: no setjmp/longjmp error handling needed,
// errors come back as a return value with a message).
#include <png.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "swarm_teleop/render/snapshot_renderer.hpp"

namespace swarm_teleop {
namespace render {

void writePng(const std::string& path, const Image& img) {
  if (img.width <= 0 || img.height <= 0 ||
      img.rgba.size() != static_cast<std::size_t>(img.width) * img.height * 4)
    throw std::runtime_error(path + ": invalid image (" + std::to_string(img.width) + "x" +
                             std::to_string(img.height) + ")");
  // The snapshot is opaque: RGB saves a quarter of the file.
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(img.width) * img.height * 3);
  for (std::size_t k = 0, n = rgb.size() / 3; k < n; ++k) std::memcpy(&rgb[3 * k], &img.rgba[4 * k], 3);
  png_image pi;
  std::memset(&pi, 0, sizeof(pi));
  pi.version = PNG_IMAGE_VERSION;
  pi.width = static_cast<png_uint_32>(img.width);
  pi.height = static_cast<png_uint_32>(img.height);
  pi.format = PNG_FORMAT_RGB;
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error(path + ": cannot open for writing: " + std::strerror(errno));
  const int ok = png_image_write_to_stdio(&pi, f, 0, rgb.data(), 0, nullptr);
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) {
    const std::string msg = ok ? "write failed" : pi.message;
    png_image_free(&pi);
    throw std::runtime_error(path + ": " + msg);
  }
}

Image readPng(const std::string& path) {
  png_image pi;
  std::memset(&pi, 0, sizeof(pi));
  pi.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&pi, path.c_str())) throw std::runtime_error(path + ": " + pi.message);
  pi.format = PNG_FORMAT_RGBA;  // RGB files get alpha 255
  Image img;
  img.width = static_cast<int>(pi.width);
  img.height = static_cast<int>(pi.height);
  img.rgba.resize(PNG_IMAGE_SIZE(pi));
  if (!png_image_finish_read(&pi, nullptr, img.rgba.data(), 0, nullptr)) {
    const std::string msg = pi.message;
    png_image_free(&pi);
    throw std::runtime_error(path + ": " + msg);
  }
  return img;
}

}  // namespace render
}  // namespace swarm_teleop
