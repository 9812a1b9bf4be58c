#include "facefit/io/image.h"

#include <glog/logging.h>
#include <stb_image.h>
#include <stb_image_write.h>

#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"

namespace facefit {

Image ReadImage(const std::string& path) {
  int width = 0, height = 0, channels = 0;
  // The header alone first, so a corrupt size is refused before stb allocates for it.
  if (stbi_info(path.c_str(), &width, &height, &channels) == 0) {
    throw InputError(path + ": cannot read image (" + std::string(stbi_failure_reason()) + ")");
  }
  if (static_cast<long long>(width) * height > kMaxImagePixels) {
    ThrowExpected(path, "an image of at most " + std::to_string(kMaxImagePixels) + " pixels",
                  std::to_string(width) + " x " + std::to_string(height) + " in its header");
  }
  std::uint8_t* data = stbi_load(path.c_str(), &width, &height, &channels, 0);
  if (data == nullptr) {
    throw InputError(path + ": cannot read image (" + std::string(stbi_failure_reason()) + ")");
  }
  Image image;
  image.width = width;
  image.height = height;
  image.channels = channels;
  image.pixels.assign(data, data + static_cast<size_t>(width) * height * channels);
  stbi_image_free(data);
  return image;
}

bool ReadImageInfo(const std::string& path, int* width, int* height, int* channels) {
  return stbi_info(path.c_str(), width, height, channels) != 0;
}

std::vector<std::uint8_t> EncodePng(const Image& image) {
  CHECK(!image.empty());
  CHECK_EQ(image.pixels.size(), static_cast<size_t>(image.width) * image.height * image.channels);
  std::vector<std::uint8_t> bytes;
  auto append = [](void* context, void* data, int size) {
    auto* out = static_cast<std::vector<std::uint8_t>*>(context);
    const auto* begin = static_cast<const std::uint8_t*>(data);
    out->insert(out->end(), begin, begin + size);
  };
  const int ok = stbi_write_png_to_func(append, &bytes, image.width, image.height, image.channels,
                                        image.pixels.data(), image.width * image.channels);
  CHECK(ok) << "stb failed to encode a PNG";
  return bytes;
}

void WritePng(const std::string& path, const Image& image) {
  const std::vector<std::uint8_t> bytes = EncodePng(image);
  WriteFileAtomically(path, std::string(bytes.begin(), bytes.end()), /*binary=*/true);
}

}  // namespace facefit
