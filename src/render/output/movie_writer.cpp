#include "render/output/movie_writer.hpp"

#include "render/output/av_error.hpp"

#include "io/atomic_file.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <mutex>
#include <system_error>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

namespace gpf::render {

namespace {

// Encoders tried after the requested one: H.264 first (plays everywhere), then MPEG-4 part 2,
// which FFmpeg always builds in, so a movie is written even without the GPL x264.
const char* const kFallbacks[] = {"libx264", "libopenh264", "mpeg4"};

}  // namespace

struct MovieWriter::Impl {
  std::filesystem::path path, temp;
  int width = 0, height = 0;  // as given (frames must match)
  int fps = 0;
  std::string codec;
  AVFormatContext* format = nullptr;
  AVCodecContext* encoder = nullptr;
  AVStream* stream = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  SwsContext* sws = nullptr;
  int even_w = 0, even_h = 0;  // as encoded
  bool closed = false;
  long frames = 0;

  [[noreturn]] void fail(const std::string& what, int code) const {
    throw MovieError(fmt::format("{}: {}: {}", path.string(), what, av_error(code)));
  }

  // Impl, not MovieWriter, cleans up: a constructor that throws never runs ~MovieWriter, but
  // its fully built impl_ is still destroyed. An unfinished movie is removed, never renamed.
  ~Impl() {
    release();
    if (!closed) {
      std::error_code ignored;
      std::filesystem::remove(temp, ignored);
    }
  }

  void release() noexcept {
    sws_freeContext(sws);
    sws = nullptr;
    av_packet_free(&packet);
    av_frame_free(&frame);
    avcodec_free_context(&encoder);
    if (format) {
      if (format->pb) avio_closep(&format->pb);
      avformat_free_context(format);
      format = nullptr;
    }
  }

  // Moves every packet the encoder has ready into the file. Durations are set here because
  // libx264 leaves them 0, and the mp4 muxer then guesses the last frame's length (the frame
  // rate and duration come out wrong).
  void drain() {
    for (;;) {
      const int rc = avcodec_receive_packet(encoder, packet);
      if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF) return;
      if (rc < 0) fail("encoding failed", rc);
      if (packet->duration == 0) packet->duration = 1;  // one frame in the encoder's 1/fps
      av_packet_rescale_ts(packet, encoder->time_base, stream->time_base);
      packet->stream_index = stream->index;
      const int wrc = av_interleaved_write_frame(format, packet);  // takes the packet's data
      if (wrc < 0) fail("writing a frame failed", wrc);
    }
  }
};

MovieWriter::MovieWriter(const std::filesystem::path& path, int width, int height, int fps,
                         const MovieOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  m.temp = path;
  m.temp += ".part";
  m.width = width;
  m.height = height;
  m.fps = fps;
  if (width < 2 || height < 2 || fps <= 0)
    throw MovieError(
        fmt::format("{}: a movie needs at least 2x2 pixels and fps > 0 (got {}x{} at {})",
                    path.string(), width, height, fps));
  const int even_w = m.even_w = width & ~1, even_h = m.even_h = height & ~1;
  if (even_w != width || even_h != height)
    std::fprintf(stderr, "note: %s: yuv420p needs even sizes, %dx%d frames are cropped to %dx%d\n",
                 path.string().c_str(), width, height, even_w, even_h);

  // libx264 and the mp4 muxer report every movie's settings and statistics at info level, which
  // would bury gpf's own progress lines; warnings and errors still come through.
  static std::once_flag quiet;
  std::call_once(quiet, [] {
    if (av_log_get_level() > AV_LOG_WARNING) av_log_set_level(AV_LOG_WARNING);
  });

  // The requested encoder, then the fallbacks; the note about a fallback is printed once per
  // process, since a sweep writes many movies with the same build.
  const AVCodec* codec = avcodec_find_encoder_by_name(options.codec.c_str());
  if (!codec) {
    for (const char* name : kFallbacks)
      if ((codec = avcodec_find_encoder_by_name(name))) break;
    if (!codec)
      throw MovieError(
          fmt::format("{}: no H.264 or MPEG-4 encoder in this libavcodec", path.string()));
    static std::once_flag noted;
    std::call_once(noted, [&] {
      std::fprintf(stderr, "note: encoder %s is not available, movies use %s instead\n",
                   options.codec.c_str(), codec->name);
    });
  }
  m.codec = codec->name;

  int rc = avformat_alloc_output_context2(&m.format, nullptr, "mp4", m.temp.c_str());
  if (rc < 0 || !m.format) m.fail("cannot set up an MP4 file", rc < 0 ? rc : AVERROR(ENOMEM));
  m.stream = avformat_new_stream(m.format, nullptr);
  m.encoder = avcodec_alloc_context3(codec);
  m.frame = av_frame_alloc();
  m.packet = av_packet_alloc();
  if (!m.stream || !m.encoder || !m.frame || !m.packet)
    m.fail("setting up the encoder", AVERROR(ENOMEM));
  AVCodecContext* e = m.encoder;
  e->width = even_w;
  e->height = even_h;
  e->pix_fmt = AV_PIX_FMT_YUV420P;
  e->time_base = AVRational{1, fps};  // pts counts frames
  e->framerate = AVRational{fps, 1};
  e->thread_count = std::max(1, options.threads);
  // swscale's default RGB->YUV is BT.601 limited range; saying so lets players undo it exactly.
  e->colorspace = AVCOL_SPC_SMPTE170M;
  e->color_range = AVCOL_RANGE_MPEG;
  if (m.codec == "libx264") {
    av_opt_set(e->priv_data, "preset", options.preset.c_str(), 0);
    av_opt_set(e->priv_data, "crf", std::to_string(options.crf).c_str(), 0);
  } else if (m.codec == "libopenh264") {
    e->bit_rate = std::int64_t(even_w) * even_h * fps / 8;  // no CRF: ~0.125 bit per pixel
  } else {
    // mpeg4 has no CRF; a fixed quantiser is its constant-quality mode. crf 23 -> q 3.
    e->flags |= AV_CODEC_FLAG_QSCALE;
    e->global_quality = FF_QP2LAMBDA * std::clamp(options.crf / 6, 2, 31);
  }
  if (m.format->oformat->flags & AVFMT_GLOBALHEADER) e->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;

  auto check = [&](int code, const char* what) {
    if (code < 0) m.fail(what, code);
  };
  check(avcodec_open2(e, codec, nullptr), "cannot open the encoder");
  check(avcodec_parameters_from_context(m.stream->codecpar, e), "cannot set the stream parameters");
  m.stream->time_base = e->time_base;
  m.stream->avg_frame_rate = e->framerate;
  // FFmpeg's file protocol follows links: a stale temporary goes first, and a link there is an
  // error rather than a file gpf writes through.
  try {
    remove_stale_file(m.temp);
  } catch (const std::runtime_error& e) {
    throw MovieError(e.what());
  }
  check(avio_open(&m.format->pb, m.temp.c_str(), AVIO_FLAG_WRITE), "cannot open for writing");
  AVDictionary* muxer_options = nullptr;
  // faststart: the muxer rewrites the file at the end with moov before mdat.
  av_dict_set(&muxer_options, "movflags", "+faststart", 0);
  rc = avformat_write_header(m.format, &muxer_options);
  av_dict_free(&muxer_options);
  check(rc, "cannot write the MP4 header");

  m.frame->format = e->pix_fmt;
  m.frame->width = even_w;
  m.frame->height = even_h;
  check(av_frame_get_buffer(m.frame, 0), "cannot allocate a frame");
  // Source even_w x even_h with the full image's stride below: the crop costs no copy.
  m.sws = sws_getContext(even_w, even_h, AV_PIX_FMT_RGBA, even_w, even_h, AV_PIX_FMT_YUV420P,
                         SWS_BILINEAR, nullptr, nullptr, nullptr);
  if (!m.sws) m.fail("cannot set up RGBA -> yuv420p conversion", AVERROR(ENOMEM));
}

MovieWriter::~MovieWriter() = default;

void MovieWriter::add(const Image& image) {
  Impl& m = *impl_;
  if (m.closed) throw MovieError(fmt::format("{}: add() after close()", m.path.string()));
  if (image.width != m.width || image.height != m.height ||
      image.rgba.size() != std::size_t(image.width) * image.height * 4)
    throw MovieError(fmt::format("{}: frame is {}x{}, the movie {}x{}", m.path.string(),
                                 image.width, image.height, m.width, m.height));
  // The encoder may still hold the previous frame's buffer (lookahead); copy-on-write then.
  int rc = av_frame_make_writable(m.frame);
  if (rc < 0) m.fail("cannot allocate a frame", rc);
  const std::uint8_t* src[1] = {image.rgba.data()};
  const int src_stride[1] = {image.width * 4};
  sws_scale(m.sws, src, src_stride, 0, m.encoder->height, m.frame->data, m.frame->linesize);
  m.frame->pts = m.frames;
  rc = avcodec_send_frame(m.encoder, m.frame);
  if (rc < 0) m.fail("encoding failed", rc);
  ++m.frames;
  m.drain();
}

void MovieWriter::close() {
  Impl& m = *impl_;
  if (m.closed) return;
  int rc = avcodec_send_frame(m.encoder, nullptr);  // flush: B-frames and lookahead come out
  if (rc < 0) m.fail("flushing the encoder failed", rc);
  m.drain();
  rc = av_write_trailer(m.format);
  if (rc < 0) m.fail("writing the MP4 trailer failed", rc);
  rc = avio_closep(&m.format->pb);
  if (rc < 0) m.fail("closing the file failed", rc);
  m.closed = true;
  std::error_code ec;
  std::filesystem::rename(m.temp, m.path, ec);
  if (ec) {
    std::filesystem::remove(m.temp, ec);
    throw MovieError(
        fmt::format("{}: cannot rename the finished movie into place", m.path.string()));
  }
}

const std::string& MovieWriter::codec_name() const {
  return impl_->codec;
}
int MovieWriter::width() const {
  return impl_->even_w;
}
int MovieWriter::height() const {
  return impl_->even_h;
}
long MovieWriter::frames() const {
  return impl_->frames;
}

}  // namespace gpf::render
