// MovieWriter: the movie is read back with libavformat/libavcodec (not with the writer's own
// code) and checked for what a player relies on: codec, frame count, size, duration, moov before
// mdat, and pixels that still look like the frames that went in.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include "render/output/frame_queue.hpp"
#include "render/output/frame_sink.hpp"
#include "render/output/movie_concat.hpp"
#include "render/output/movie_writer.hpp"
#include "render/output/png_writer.hpp"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libswscale/swscale.h>
}

using namespace gpf::render;
namespace fs = std::filesystem;

namespace {

constexpr Rgba8 kBackground{20, 40, 160, 255};
constexpr Rgba8 kSquare{230, 200, 30, 255};
constexpr int kSide = 16;

// Frame k: a kSide square whose left edge moves 4 pixels a frame, so frames differ and their
// order can be checked.
int square_x(int k) {
  return 2 + 4 * k;
}
constexpr int kSquareY = 16;

Image frame(int w, int h, int k) {
  Image image(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool in =
          x >= square_x(k) && x < square_x(k) + kSide && y >= kSquareY && y < kSquareY + kSide;
      const Rgba8 c = in ? kSquare : kBackground;
      std::uint8_t* p = &image.rgba[(std::size_t(y) * w + x) * 4];
      p[0] = c.r, p[1] = c.g, p[2] = c.b, p[3] = c.a;
    }
  return image;
}

std::string fmt_frame(int k) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%06d.png", k);
  return name;
}

fs::path temp_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("gpf_test_movie_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// The file's top-level MP4 boxes in order (ISO 14496-12: 32-bit size and type, size 1 means a
// 64-bit size follows, size 0 runs to the end of the file).
std::vector<std::string> top_level_boxes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<std::string> boxes;
  const std::uint64_t file_size = fs::file_size(path);
  std::uint64_t pos = 0;
  while (pos + 8 <= file_size) {
    in.seekg(std::streamoff(pos));
    unsigned char head[16];
    in.read(reinterpret_cast<char*>(head), 8);
    std::uint64_t size = 0;
    for (int i = 0; i < 4; ++i) size = size << 8 | head[i];
    boxes.emplace_back(reinterpret_cast<char*>(head + 4), 4);
    if (size == 1) {
      in.read(reinterpret_cast<char*>(head + 8), 8);
      size = 0;
      for (int i = 8; i < 16; ++i) size = size << 8 | head[i];
    } else if (size == 0) {
      size = file_size - pos;
    }
    if (size < 8) break;  // corrupt: stop rather than loop
    pos += size;
  }
  return boxes;
}

struct Decoded {
  AVCodecID codec = AV_CODEC_ID_NONE;
  int width = 0, height = 0;
  double duration = 0;  // seconds, from the stream
  AVRational frame_rate{0, 1};
  std::vector<Image> frames;  // decoded and converted back to RGBA
};

// Decodes every frame with libavcodec and converts it back to RGBA with swscale's default
// (BT.601 limited range, the inverse of what the writer used).
Decoded decode(const fs::path& path) {
  Decoded d;
  AVFormatContext* format = nullptr;
  if (avformat_open_input(&format, path.c_str(), nullptr, nullptr) < 0) return d;
  avformat_find_stream_info(format, nullptr);
  const int index = av_find_best_stream(format, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  if (index < 0) {
    avformat_close_input(&format);
    return d;
  }
  AVStream* stream = format->streams[index];
  d.codec = stream->codecpar->codec_id;
  d.width = stream->codecpar->width;
  d.height = stream->codecpar->height;
  d.duration = stream->duration * av_q2d(stream->time_base);
  d.frame_rate = stream->avg_frame_rate;
  const AVCodec* codec = avcodec_find_decoder(d.codec);
  AVCodecContext* decoder = avcodec_alloc_context3(codec);
  avcodec_parameters_to_context(decoder, stream->codecpar);
  avcodec_open2(decoder, codec, nullptr);
  AVPacket* packet = av_packet_alloc();
  AVFrame* picture = av_frame_alloc();
  SwsContext* sws = nullptr;
  auto receive = [&] {
    while (avcodec_receive_frame(decoder, picture) == 0) {
      sws = sws_getCachedContext(sws, picture->width, picture->height,
                                 AVPixelFormat(picture->format), picture->width, picture->height,
                                 AV_PIX_FMT_RGBA, SWS_BILINEAR, nullptr, nullptr, nullptr);
      Image image(picture->width, picture->height);
      std::uint8_t* dst[1] = {image.rgba.data()};
      const int dst_stride[1] = {image.width * 4};
      sws_scale(sws, picture->data, picture->linesize, 0, picture->height, dst, dst_stride);
      d.frames.push_back(std::move(image));
    }
  };
  while (av_read_frame(format, packet) >= 0) {
    if (packet->stream_index == index) avcodec_send_packet(decoder, packet);
    av_packet_unref(packet);
    receive();
  }
  avcodec_send_packet(decoder, nullptr);
  receive();
  sws_freeContext(sws);
  av_frame_free(&picture);
  av_packet_free(&packet);
  avcodec_free_context(&decoder);
  avformat_close_input(&format);
  return d;
}

// Mean colour of the w x h block at (x0, y0).
std::array<double, 3> mean(const Image& image, int x0, int y0, int w, int h) {
  std::array<double, 3> sum{0, 0, 0};
  for (int y = y0; y < y0 + h; ++y)
    for (int x = x0; x < x0 + w; ++x) {
      const Rgba8 c = image.at(x, y);
      sum[0] += c.r, sum[1] += c.g, sum[2] += c.b;
    }
  for (double& s : sum) s /= double(w) * h;
  return sum;
}

// Tolerance for a block's mean colour: yuv420p at 8 bits limited range rounds each channel by
// about 1 level on the way in and out, and CRF 23 on flat areas adds a few more; the inner
// block (2 pixels away from every edge) avoids the chroma shared with the other colour. 8 of 255
// still tells the square (230, 200, 30) from the background (20, 40, 160) by a factor > 15.
constexpr double kColourTolerance = 8;

// The quality that tolerance was set for: the writer at CRF 23. The default (28, chosen for 1080p
// movies) blurs the few flat blocks of these 64- and 96-pixel test frames a little more.
MovieOptions test_options() {
  MovieOptions o;
  o.crf = 23;
  return o;
}

void expect_colour(const std::array<double, 3>& got, Rgba8 want, const std::string& where) {
  EXPECT_NEAR(got[0], want.r, kColourTolerance) << where << " red";
  EXPECT_NEAR(got[1], want.g, kColourTolerance) << where << " green";
  EXPECT_NEAR(got[2], want.b, kColourTolerance) << where << " blue";
}

TEST(Movie, TwelveFramesReadBackAsWritten) {
  const fs::path dir = temp_dir("twelve");
  const fs::path path = dir / "movie.mp4";
  constexpr int kW = 64, kH = 48, kFps = 10, kFrames = 12;
  std::string codec;
  {
    MovieWriter movie(path, kW, kH, kFps, test_options());
    codec = movie.codec_name();
    for (int k = 0; k < kFrames; ++k) movie.add(frame(kW, kH, k));
    // Nothing under the final name until close(): a reader never sees half a movie.
    EXPECT_FALSE(fs::exists(path));
    movie.close();
    EXPECT_EQ(movie.frames(), kFrames);
  }
  ASSERT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(dir / "movie.mp4.part"));

  const Decoded d = decode(path);
  if (codec == "mpeg4")
    EXPECT_EQ(d.codec, AV_CODEC_ID_MPEG4);
  else
    EXPECT_EQ(d.codec, AV_CODEC_ID_H264) << "encoder " << codec;
  EXPECT_EQ(d.width, kW);
  EXPECT_EQ(d.height, kH);
  ASSERT_EQ(d.frames.size(), std::size_t(kFrames));
  EXPECT_NEAR(d.duration, double(kFrames) / kFps, 1.0 / kFps);
  EXPECT_NEAR(av_q2d(d.frame_rate), kFps, 0.01);

  // moov first (faststart), then mdat.
  const std::vector<std::string> boxes = top_level_boxes(path);
  const auto at = [&](const char* type) {
    return std::find(boxes.begin(), boxes.end(), type) - boxes.begin();
  };
  ASSERT_LT(at("moov"), std::ptrdiff_t(boxes.size()));
  ASSERT_LT(at("mdat"), std::ptrdiff_t(boxes.size()));
  EXPECT_LT(at("moov"), at("mdat"));

  // Frames in order, each with the square where that frame put it and background elsewhere.
  for (int k : {0, 5, 11}) {
    const Image& image = d.frames[std::size_t(k)];
    const std::string where = "frame " + std::to_string(k);
    expect_colour(mean(image, square_x(k) + 2, kSquareY + 2, kSide - 4, kSide - 4), kSquare,
                  where + " square");
    expect_colour(mean(image, 0, 0, kW, 12), kBackground, where + " top rows");
  }
  fs::remove_all(dir);
}

// The encoders used without libx264 must give a playable movie too: MPEG-4 part 2 (always built
// into FFmpeg) asked for by name, and an unknown name falling back with one note on stderr.
TEST(Movie, Mpeg4EncoderWritesAPlayableMovie) {
  const fs::path dir = temp_dir("mpeg4");
  const fs::path path = dir / "m4.mp4";
  MovieOptions options;
  options.codec = "mpeg4";
  MovieWriter movie(path, 64, 48, 10, options);
  ASSERT_EQ(movie.codec_name(), "mpeg4");
  for (int k = 0; k < 12; ++k) movie.add(frame(64, 48, k));
  movie.close();
  const Decoded d = decode(path);
  EXPECT_EQ(d.codec, AV_CODEC_ID_MPEG4);
  ASSERT_EQ(d.frames.size(), 12u);
  EXPECT_NEAR(d.duration, 1.2, 0.1);
  // MPEG-4 part 2 at q 3 is coarser than x264 at CRF 23: twice the tolerance.
  const Image& image = d.frames[5];
  const auto square = mean(image, square_x(5) + 2, kSquareY + 2, kSide - 4, kSide - 4);
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(square[std::size_t(c)], (&kSquare.r)[c], 2 * kColourTolerance) << "channel " << c;
  fs::remove_all(dir);
}

TEST(Movie, UnknownEncoderFallsBackAndSaysSo) {
  const fs::path dir = temp_dir("fallback");
  MovieOptions options;
  options.codec = "no_such_encoder";
  testing::internal::CaptureStderr();
  MovieWriter movie(dir / "f.mp4", 64, 48, 10, options);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(movie.codec_name(), "no_such_encoder");
  EXPECT_NE(err.find("no_such_encoder is not available"), std::string::npos) << err;
  EXPECT_NE(err.find(movie.codec_name()), std::string::npos) << err;
  movie.add(frame(64, 48, 0));
  movie.close();
  EXPECT_EQ(decode(dir / "f.mp4").frames.size(), 1u);
  fs::remove_all(dir);
}

TEST(Movie, OddSizesAreCroppedToEven) {
  const fs::path dir = temp_dir("odd");
  const fs::path path = dir / "odd.mp4";
  MovieWriter movie(path, 65, 49, 10, test_options());
  EXPECT_EQ(movie.width(), 64);
  EXPECT_EQ(movie.height(), 48);
  for (int k = 0; k < 3; ++k) movie.add(frame(65, 49, k));
  movie.close();
  const Decoded d = decode(path);
  EXPECT_EQ(d.width, 64);
  EXPECT_EQ(d.height, 48);
  EXPECT_EQ(d.frames.size(), 3u);
  fs::remove_all(dir);
}

TEST(Movie, UnwritablePathIsNamedInTheError) {
  const fs::path path = fs::temp_directory_path() / "gpf_no_such_dir_for_movies" / "m.mp4";
  fs::remove_all(path.parent_path());
  try {
    MovieWriter movie(path, 64, 48, 10);
    FAIL() << "expected a MovieError";
  } catch (const MovieError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    // The libav reason is included, not just "failed".
    EXPECT_NE(std::string(e.what()).find("No such file or directory"), std::string::npos)
        << e.what();
  }
}

TEST(Movie, WrongFrameSizeIsRejectedAndLeavesNoFile) {
  const fs::path dir = temp_dir("wrong");
  const fs::path path = dir / "w.mp4";
  {
    MovieWriter movie(path, 64, 48, 10);
    EXPECT_THROW(movie.add(frame(32, 48, 0)), MovieError);
  }  // destroyed without close(): abandoned
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(dir / "w.mp4.part"));
  fs::remove_all(dir);
}

// Parts of 5, 1 and 6 frames (one part as short as a checkpoint can make it), with veryfast's
// B-frames, joined without re-encoding: one movie whose frames are all the parts' in order.
TEST(Movie, PartsJoinIntoOneMovieWithEveryFrameInOrder) {
  const fs::path dir = temp_dir("join");
  const int sizes[] = {5, 1, 6};
  std::vector<fs::path> parts;
  int k = 0;
  for (int n : sizes) {
    parts.push_back(dir / ("part" + std::to_string(parts.size()) + ".mp4"));
    MovieWriter movie(parts.back(), 96, 64, 30, test_options());
    for (int i = 0; i < n; ++i) movie.add(frame(96, 64, k++));
    movie.close();
  }
  const fs::path joined = dir / "movie.mp4";
  EXPECT_EQ(concatenate_movies(parts, joined, 30), 12);
  const Decoded d = decode(joined);
  ASSERT_EQ(d.frames.size(), 12u);
  EXPECT_NEAR(d.duration, 12 / 30.0, 1e-6);
  EXPECT_EQ(d.frame_rate.num * 1, 30 * d.frame_rate.den);
  for (int i = 0; i < 12; ++i)
    expect_colour(
        mean(d.frames[std::size_t(i)], square_x(i) + 2, kSquareY + 2, kSide - 4, kSide - 4),
        kSquare, "frame " + std::to_string(i));
  EXPECT_FALSE(fs::exists(dir / "movie.mp4.part"));
  const std::vector<std::string> boxes = top_level_boxes(joined);
  const auto at = [&](const char* box) { return std::find(boxes.begin(), boxes.end(), box); };
  EXPECT_LT(at("moov"), at("mdat"));  // still playable while it downloads
  fs::remove_all(dir);
}

// x264 runs on 2 threads (MovieOptions::threads), and its output is deterministic for a fixed
// thread count: the same frames give the same file, byte for byte.
TEST(Movie, SameFramesGiveTheSameBytes) {
  const fs::path dir = temp_dir("same");
  std::string bytes[2];
  for (int run = 0; run < 2; ++run) {
    const fs::path path = dir / ("m" + std::to_string(run) + ".mp4");
    MovieWriter movie(path, 96, 64, 30);
    for (int k = 0; k < 12; ++k) movie.add(frame(96, 64, k));
    movie.close();
    std::ifstream in(path, std::ios::binary);
    bytes[run].assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  EXPECT_GT(bytes[0].size(), 1000u);
  EXPECT_TRUE(bytes[0] == bytes[1]);
  fs::remove_all(dir);
}

TEST(Movie, PartsOfOtherSizesAreNotJoined) {
  const fs::path dir = temp_dir("join_bad");
  const fs::path a = dir / "a.mp4", b = dir / "b.mp4";
  for (const auto& [path, w] : {std::pair{a, 96}, std::pair{b, 64}}) {
    MovieWriter movie(path, w, 64, 30);
    movie.add(frame(w, 64, 0));
    movie.close();
  }
  try {
    concatenate_movies({a, b}, dir / "movie.mp4", 30);
    FAIL() << "parts of different sizes were joined";
  } catch (const MovieError& e) {
    EXPECT_NE(std::string(e.what()).find("b.mp4"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "movie.mp4"));
  EXPECT_FALSE(fs::exists(dir / "movie.mp4.part"));
  fs::remove_all(dir);
}

TEST(FrameQueue, FramesAreConsumedInOrderAndErrorsReachThePusher) {
  std::vector<std::uint64_t> seen;
  std::vector<int> first_pixel;
  {
    FrameQueue q(
        [&](const Image& image, std::uint64_t index) {
          seen.push_back(index);
          first_pixel.push_back(image.rgba[0]);
        },
        2);
    Image image(4, 4);
    for (std::uint64_t k = 0; k < 20; ++k) {
      image.rgba[0] = std::uint8_t(k);  // the queue must hold a copy, not the caller's buffer
      q.push(image, k);
    }
    q.drain();
  }
  ASSERT_EQ(seen.size(), 20u);
  for (std::size_t k = 0; k < 20; ++k) {
    EXPECT_EQ(seen[k], k);
    EXPECT_EQ(first_pixel[k], int(k));
  }
  FrameQueue failing(
      [](const Image&, std::uint64_t index) {
        if (index == 3) throw std::runtime_error("disk full at frame 3");
      },
      2);
  const Image image(4, 4);
  bool thrown = false;
  try {
    for (std::uint64_t k = 0; k < 100; ++k) failing.push(image, k);
    failing.drain();
  } catch (const std::runtime_error& e) {
    thrown = true;
    EXPECT_STREQ(e.what(), "disk full at frame 3");
  }
  EXPECT_TRUE(thrown);
}

// A run killed after its checkpoint at frame 6 and resumed from it: the resumed sink drops what
// was written after the checkpoint and its movie has frames 0..9, each once, in order.
TEST(FrameSink, ResumedMovieHoldsEveryFrameOnce) {
  const fs::path dir = temp_dir("sink");
  FrameSinkOptions o;
  o.dir = dir;
  o.png = true;
  o.movie = true;
  // The test is about which frame lands where; at CRF 23 a 3-frame part of this tiny flat
  // picture comes out ~9 levels off in red, at CRF 12 well inside the tolerance.
  o.movie_options.crf = 12;
  {
    FrameSink sink(o, 0, false);
    for (std::uint64_t k = 0; k < 3; ++k) sink.add(frame(96, 64, int(k)), k);
    sink.checkpoint();
    for (std::uint64_t k = 3; k < 6; ++k) sink.add(frame(96, 64, int(k)), k);
    sink.checkpoint();  // the checkpoint the run resumes from: 6 frames
    for (std::uint64_t k = 6; k < 8; ++k) sink.add(frame(96, 64, int(k)), k);
    sink.checkpoint();  // closed, but the kill came before its checkpoint file was written
    sink.add(frame(96, 64, 8), 8);
  }  // killed: the open part is abandoned
  // A SIGKILL leaves the open part's temporary file behind, too.
  std::ofstream(dir / "movie-parts" / "open_000008.mp4.part") << "half a movie";
  EXPECT_TRUE(fs::exists(dir / "movie-parts" / FrameSink::part_name(6, 8)));
  {
    FrameSink sink(o, 6, true);
    EXPECT_FALSE(fs::exists(dir / "movie-parts" / FrameSink::part_name(6, 8)));
    EXPECT_FALSE(fs::exists(dir / "movie-parts" / "open_000008.mp4.part"));
    for (std::uint64_t k = 6; k < 10; ++k) sink.add(frame(96, 64, int(k)), k);
    sink.finish();
    EXPECT_EQ(sink.report().movie_frames, 10);
    EXPECT_EQ(sink.report().parts, 3);  // 0-3, 3-6, 6-10
  }
  EXPECT_FALSE(fs::exists(dir / "movie-parts"));
  const Decoded d = decode(dir / "movie.mp4");
  ASSERT_EQ(d.frames.size(), 10u);
  for (int i = 0; i < 10; ++i)
    expect_colour(
        mean(d.frames[std::size_t(i)], square_x(i) + 2, kSquareY + 2, kSide - 4, kSide - 4),
        kSquare, "frame " + std::to_string(i));
  // The PNG files are the frames as drawn, lossless.
  for (int i = 0; i < 10; ++i)
    EXPECT_TRUE(read_png(dir / "frames" / fmt_frame(i)).rgba == frame(96, 64, i).rgba) << i;
  fs::remove_all(dir);
}

// A part removed by hand (or a run begun by a gpf that encoded its movie from the PNG files at
// the end): the resumed sink encodes the missing frames again from their PNG files.
TEST(FrameSink, MissingPartsAreEncodedAgainFromThePngFiles) {
  const fs::path dir = temp_dir("sink_png");
  FrameSinkOptions o;
  o.dir = dir;
  o.movie = true;
  o.movie_options.crf = 12;  // as above: the test is about order, not the codec's quality
  {
    FrameSink sink(o, 0, false);
    for (std::uint64_t k = 0; k < 3; ++k) sink.add(frame(96, 64, int(k)), k);
    sink.checkpoint();
    for (std::uint64_t k = 3; k < 7; ++k) sink.add(frame(96, 64, int(k)), k);
    sink.checkpoint();
  }
  fs::remove(dir / "movie-parts" / FrameSink::part_name(0, 3));
  FrameSink sink(o, 7, true);
  for (std::uint64_t k = 7; k < 9; ++k) sink.add(frame(96, 64, int(k)), k);
  sink.finish();
  EXPECT_EQ(sink.report().parts, 2);  // 0-7 encoded again, 7-9
  const Decoded d = decode(dir / "movie.mp4");
  ASSERT_EQ(d.frames.size(), 9u);
  for (int i = 0; i < 9; ++i)
    expect_colour(
        mean(d.frames[std::size_t(i)], square_x(i) + 2, kSquareY + 2, kSide - 4, kSide - 4),
        kSquare, "frame " + std::to_string(i));
  fs::remove_all(dir);
}

TEST(FrameSink, MissingPartsAreOneErrorAndPngOnlyWritesNoMovie) {
  const fs::path dir = temp_dir("sink_missing");
  FrameSinkOptions o;
  o.dir = dir;
  o.movie = true;
  o.png = false;
  {
    FrameSink sink(o, 0, false);
    for (std::uint64_t k = 0; k < 4; ++k) sink.add(frame(96, 64, int(k)), k);
    sink.checkpoint();
  }
  // The checkpoint claims 6 frames, the parts hold 4, and there are no PNG files to encode
  // the rest from: the movie cannot be completed.
  try {
    FrameSink sink(o, 6, true);
    FAIL() << "a movie with a gap was resumed";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("movie-parts"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("frame_000004.png"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "frames"));  // png = false writes none
  // A new sink in the folder removes nothing: clearing an old run's parts is the run folder's
  // job (io/run_folder.hpp, by its manifest), never the sink's.
  o.movie = false;
  o.png = true;
  FrameSink sink(o, 0, false);
  sink.add(frame(96, 64, 0), 0);
  sink.finish();
  EXPECT_TRUE(fs::exists(dir / "movie-parts" / FrameSink::part_name(0, 4)));
  EXPECT_FALSE(fs::exists(dir / "movie.mp4"));
  EXPECT_TRUE(fs::exists(dir / "frames" / fmt_frame(0)));
  fs::remove_all(dir);
}

// The size the scenes render at by default: frames encode, decode to that size, in order.
// (Its speed is gpf bench --render's to measure, not the test suite's.)
TEST(Movie, FullHdFramesReadBackAsWritten) {
  const fs::path dir = temp_dir("full-hd");
  const fs::path path = dir / "movie.mp4";
  constexpr int kW = 1920, kH = 1080, kFrames = 6;
  {
    MovieWriter movie(path, kW, kH, 30, test_options());
    for (int k = 0; k < kFrames; ++k) movie.add(frame(kW, kH, k * 20));
    movie.close();
    EXPECT_EQ(movie.frames(), kFrames);
  }
  const Decoded d = decode(path);
  EXPECT_EQ(d.width, kW);
  EXPECT_EQ(d.height, kH);
  ASSERT_EQ(d.frames.size(), std::size_t(kFrames));
  for (int k : {0, kFrames - 1}) {
    const Image& image = d.frames[std::size_t(k)];
    const std::string where = "frame " + std::to_string(k);
    expect_colour(mean(image, square_x(k * 20) + 2, kSquareY + 2, kSide - 4, kSide - 4), kSquare,
                  where + " square");
    expect_colour(mean(image, 0, 0, kW, 12), kBackground, where + " top rows");
  }
  fs::remove_all(dir);
}

}  // namespace
