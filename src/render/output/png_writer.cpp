#include "render/output/png_writer.hpp"

#include <fcntl.h>
#include <png.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

namespace gpf::render {

namespace {

// libpng reports errors by longjmp. These helpers keep every C++ object outside the function
// that calls setjmp, so the jump skips no destructors; they return an empty string on success
// and libpng's message otherwise.
struct ErrorBuffer {
  char message[256] = {};
};

void on_png_error(png_structp png, png_const_charp message) {
  auto* e = static_cast<ErrorBuffer*>(png_get_error_ptr(png));
  std::snprintf(e->message, sizeof e->message, "%s", message);
  png_longjmp(png, 1);
}

void on_png_warning(png_structp, png_const_charp) {}

// The PNG is written here rather than by libpng so that the deflate stream can be made in
// parallel: the filtered rows are cut into bands of a fixed height, each band is compressed
// on its own (no dictionary shared across bands) and ended with a sync flush, so that the
// bands' raw deflate data simply concatenate into one zlib stream, as pigz does. The band
// height is fixed, not derived from the thread count, so the bytes never depend on the
// threads. Each band is one IDAT chunk; zlib's header opens the first, the combined adler32
// closes the stream in a last, 4-byte chunk.
constexpr int kBandRows = 32;

void put32(std::uint8_t* p, std::uint32_t v) {
  p[0] = std::uint8_t(v >> 24), p[1] = std::uint8_t(v >> 16), p[2] = std::uint8_t(v >> 8);
  p[3] = std::uint8_t(v);
}

// A whole chunk, length, type, data and CRC, from type and data.
void append_chunk(std::vector<std::uint8_t>& out, const char type[4], const std::uint8_t* data,
                  std::size_t size) {
  const std::size_t at = out.size();
  out.resize(at + 12 + size);
  std::uint8_t* p = out.data() + at;
  put32(p, std::uint32_t(size));
  std::memcpy(p + 4, type, 4);
  if (size) std::memcpy(p + 8, data, size);
  put32(p + 8 + size, std::uint32_t(::crc32(0, p + 4, uInt(size + 4))));
}

struct Band {
  std::unique_ptr<std::uint8_t[]> chunk;  // the IDAT chunk of this band
  std::size_t size = 0;                   // of chunk
  std::uint32_t adler = 1;
  std::size_t raw_size = 0;
  bool ok = false;
};

// Byte-wise a - b (mod 256) of the four bytes of two words at once.
inline std::uint32_t sub_bytes(std::uint32_t a, std::uint32_t b) {
  constexpr std::uint32_t kHigh = 0x80808080u;
  return ((a | kHigh) - (b & ~kHigh)) ^ ((a ^ ~b) & kHigh);
}

// zlib's adler32 takes ~10 instructions a byte; a filtered frame is mostly zeros, and a word
// of zeros only adds 8 a to b. Sums are reduced every 2^20 bytes, far below overflow.
std::uint32_t adler32_of(const std::uint8_t* p, std::size_t n) {
  constexpr std::uint64_t kMod = 65521;
  std::uint64_t a = 1, b = 0;
  while (n > 0) {
    std::size_t m = std::min<std::size_t>(n, std::size_t(1) << 20);
    n -= m;
    for (; m >= 8; m -= 8, p += 8) {
      std::uint64_t w;
      std::memcpy(&w, p, 8);
      if (w == 0) {
        b += 8 * a;
        continue;
      }
      for (int k = 0; k < 8; ++k) a += p[k], b += a;
    }
    for (; m > 0; --m) a += *p++, b += a;
    a %= kMod;
    b %= kMod;
  }
  return std::uint32_t(b << 16 | a);
}

// Rows [y0, y1) filtered and deflated. SUB (each byte minus the same channel of the pixel to
// its left) turns a frame's flat background and disk interiors into runs of zeros, which
// zlib's RLE strategy matches at distance 1; with no filter an RGB colour repeats only every
// three bytes and RLE finds nothing to match.
void compress_band(const Image& image, const PngOptions& options, int y0, int y1, bool first,
                   bool last, Band& band) {
  const std::size_t bpp = options.alpha ? 4 : 3;
  const std::size_t w = std::size_t(image.width), stride = 1 + w * bpp;
  band.raw_size = stride * std::size_t(y1 - y0);
  // Pixels are stored as whole words, so an RGB row spills one byte into the next row's
  // filter byte (written after it) or, for the last row, into the spare word at the end.
  const std::unique_ptr<std::uint8_t[]> raw(new std::uint8_t[band.raw_size + 4]);
  for (int y = y0; y < y1; ++y) {
    const std::uint8_t* src = image.rgba.data() + std::size_t(y) * w * 4;
    std::uint8_t* dst = raw.get() + std::size_t(y - y0) * stride;
    *dst++ = options.sub_filter ? 1 : 0;
    std::uint32_t left = 0;
    for (std::size_t x = 0; x < w; ++x, src += 4, dst += bpp) {
      std::uint32_t px;
      std::memcpy(&px, src, 4);
      const std::uint32_t out = options.sub_filter ? sub_bytes(px, left) : px;
      std::memcpy(dst, &out, 4);
      left = px;
    }
  }
  band.adler = adler32_of(raw.get(), band.raw_size);
  z_stream z{};
  if (deflateInit2(&z, options.compression, Z_DEFLATED, -15, 8, Z_RLE) != Z_OK) return;
  // Room for the chunk's length and type, zlib's header, the band and the CRC.
  const std::size_t head = 8 + (first ? 2 : 0);
  const std::size_t room = head + deflateBound(&z, uLong(band.raw_size)) + 16 + 4;
  band.chunk.reset(new std::uint8_t[room]);
  z.next_in = raw.get();
  z.avail_in = uInt(band.raw_size);
  z.next_out = band.chunk.get() + head;
  z.avail_out = uInt(room - head - 4);
  const int rc = deflate(&z, last ? Z_FINISH : Z_SYNC_FLUSH);
  const std::size_t size = head - 8 + z.total_out;
  deflateEnd(&z);
  // A sync flush that filled the buffer may not be complete; the bound leaves room to spare.
  if (rc != (last ? Z_STREAM_END : Z_OK) || z.avail_in != 0 || z.avail_out == 0) return;
  std::uint8_t* p = band.chunk.get();
  put32(p, std::uint32_t(size));
  std::memcpy(p + 4, "IDAT", 4);
  if (first) {
    // CMF: deflate with a 32 kB window; FLG: the check bits and a level hint.
    const int level = options.compression <= 1 ? 0 : options.compression < 6 ? 1 : 2;
    p[8] = 0x78;
    p[9] = std::uint8_t(level << 6);
    p[9] = std::uint8_t(p[9] + (31 - (0x78 * 256 + p[9]) % 31));
  }
  put32(p + 8 + size, std::uint32_t(::crc32(0, p + 4, uInt(size + 4))));
  band.size = 12 + size;
  band.ok = true;
}

unsigned png_threads(int requested, int bands) {
  const unsigned n = requested > 0
                         ? unsigned(requested)
                         : std::min(8u, std::max(1u, std::thread::hardware_concurrency()));
  return std::min(n, unsigned(bands));
}

// The whole file in memory, or an empty vector if zlib failed.
std::vector<std::uint8_t> encode(const Image& image, const PngOptions& options) {
  const int bands = (image.height + kBandRows - 1) / kBandRows;
  std::vector<Band> out(static_cast<std::size_t>(bands));
  std::atomic<int> next{0};
  const auto work = [&] {
    for (int k; (k = next.fetch_add(1)) < bands;) {
      // Out of memory in a helper thread would end the program; the band stays not ok instead.
      try {
        compress_band(image, options, k * kBandRows, std::min(image.height, (k + 1) * kBandRows),
                      k == 0, k == bands - 1, out[std::size_t(k)]);
      } catch (const std::bad_alloc&) {
      }
    }
  };
  {
    std::vector<std::jthread> helpers;
    for (unsigned t = 1; t < png_threads(options.threads, bands); ++t) helpers.emplace_back(work);
    work();
  }
  std::vector<std::uint8_t> file;
  std::size_t total = 8 + 25 + 16 + 12;
  for (const Band& b : out) total += b.size;
  file.reserve(total);
  static constexpr std::uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  file.insert(file.end(), kSignature, kSignature + 8);
  std::uint8_t ihdr[13];
  put32(ihdr, std::uint32_t(image.width));
  put32(ihdr + 4, std::uint32_t(image.height));
  ihdr[8] = 8;                         // bit depth
  ihdr[9] = options.alpha ? 6 : 2;     // RGBA or RGB
  ihdr[10] = ihdr[11] = ihdr[12] = 0;  // deflate, adaptive filters, no interlace
  append_chunk(file, "IHDR", ihdr, 13);
  uLong adler = 1;
  for (const Band& b : out) {
    if (!b.ok) return {};
    file.insert(file.end(), b.chunk.get(), b.chunk.get() + b.size);
    adler = adler32_combine(adler, b.adler, z_off_t(b.raw_size));
  }
  std::uint8_t trailer[4];
  put32(trailer, std::uint32_t(adler));
  append_chunk(file, "IDAT", trailer, 4);
  append_chunk(file, "IEND", nullptr, 0);
  return file;
}

bool decode(std::FILE* file, Image& image, ErrorBuffer& error) {
  png_structp png =
      png_create_read_struct(PNG_LIBPNG_VER_STRING, &error, on_png_error, on_png_warning);
  if (!png) {
    std::snprintf(error.message, sizeof error.message, "out of memory");
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (!info || setjmp(png_jmpbuf(png))) {
    if (!info) std::snprintf(error.message, sizeof error.message, "out of memory");
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_init_io(png, file);
  png_read_info(png, info);
  const png_uint_32 width = png_get_image_width(png, info);
  const png_uint_32 height = png_get_image_height(png, info);
  const int type = png_get_color_type(png, info);
  if (png_get_bit_depth(png, info) == 16) png_set_strip_16(png);
  if (type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (type == PNG_COLOR_TYPE_GRAY || type == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(png);
  if (png_get_bit_depth(png, info) < 8) png_set_expand(png);
  if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
  if (!(type & PNG_COLOR_MASK_ALPHA)) png_set_filler(png, 0xff, PNG_FILLER_AFTER);
  png_read_update_info(png, info);
  if (width > 65535 || height > 65535 || png_get_rowbytes(png, info) != width * 4) {
    std::snprintf(error.message, sizeof error.message, "unsupported image layout");
    png_longjmp(png, 1);
  }
  // A jump from png_read_row below lands in this function's setjmp; image belongs to the
  // caller, so nothing here needs a destructor run.
  image.width = static_cast<int>(width);
  image.height = static_cast<int>(height);
  image.rgba.resize(static_cast<std::size_t>(width) * height * 4);
  for (png_uint_32 y = 0; y < height; ++y) {
    png_read_row(png, image.rgba.data() + static_cast<std::size_t>(y) * width * 4, nullptr);
  }
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

std::filesystem::path temporary_name(const std::filesystem::path& path) {
  static std::atomic<unsigned> counter{0};
  std::filesystem::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  return tmp;
}

}  // namespace

void write_png(const std::filesystem::path& path, const Image& image, const PngOptions& options) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgba.size() != static_cast<std::size_t>(image.width) * image.height * 4) {
    throw std::runtime_error("cannot write " + path.string() + ": image is empty or malformed");
  }
  if (options.compression < 0 || options.compression > 9) {
    throw std::runtime_error("cannot write " + path.string() + ": compression must be 0..9");
  }
  const std::vector<std::uint8_t> bytes = encode(image, options);
  if (bytes.empty()) throw std::runtime_error("cannot write " + path.string() + ": zlib failed");
  const std::filesystem::path tmp = temporary_name(path);
  // A name of its own, created here (O_EXCL): never a file or link that is already there.
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
  if (fd < 0) {
    throw std::runtime_error("cannot write " + path.string() + ": " + std::strerror(errno));
  }
  std::size_t done = 0;
  int err = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      err = n < 0 ? errno : EIO;
      break;
    }
    done += std::size_t(n);
  }
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err != 0) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw std::runtime_error("cannot write " + path.string() + ": " + std::strerror(err));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw std::runtime_error("cannot write " + path.string() + ": " + ec.message());
  }
}

Image read_png(const std::filesystem::path& path) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (!file) {
    throw std::runtime_error("cannot read " + path.string() + ": " + std::strerror(errno));
  }
  Image image;
  ErrorBuffer error;
  const bool ok = decode(file, image, error);
  std::fclose(file);
  if (!ok) throw std::runtime_error("cannot read " + path.string() + ": " + error.message);
  return image;
}

}  // namespace gpf::render
